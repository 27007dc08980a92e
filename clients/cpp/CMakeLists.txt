# The C++ client library (docs/design.md §2): calls over ZeroMQ with retries
# and CURVE, RemoteEnv and RemoteVectorEnv. It links only the wire
# (Protobuf), ZeroMQ and core (Eigen): no Bullet, HDF5, env or teacher.
add_library(demogym_client STATIC client.cc in_flight.cc remote_env.cc remote_slices.cc
  step_reply_reader.cc)
demogym_target_defaults(demogym_client)
target_link_libraries(demogym_client PUBLIC demogym_wire demogym_curve_keys PRIVATE cppzmq)

# The demonstration and evaluation jobs on top of the client (a Demonstrate
# job split into requests, its journal, server-side Evaluate with a policy):
# these need the policies (learners) and the execution protocol (teachers).
add_library(demogym_jobs STATIC demonstrations.cc)
demogym_target_defaults(demogym_jobs)
target_link_libraries(demogym_jobs PUBLIC demogym_client demogym_policy_conversion demogym_learners
  PRIVATE demogym_teachers)
