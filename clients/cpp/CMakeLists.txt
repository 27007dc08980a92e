# The C++ client library (docs/design.md §2): calls over ZeroMQ with retries
# and CURVE, and the demonstration/evaluation helpers on top of them.
add_library(demogym_client STATIC client.cc demonstrations.cc remote_env.cc step_wire.cc)
demogym_target_defaults(demogym_client)
target_link_libraries(demogym_client PUBLIC demogym_wire demogym_learners PRIVATE cppzmq)
