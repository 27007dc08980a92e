# Installing demogym (docs/design.md §1, README "Install"): the two programs,
# the C++ client library with the headers it reaches, a CMake package
# (find_package(demogym CONFIG) -> demogym::client, and with COMPONENTS jobs
# demogym::jobs), demogym.pc and demogym-jobs.pc, the systemd unit, and a .deb
# (cpack -G DEB). Included at the end of the root CMakeLists.
#
# The libraries stay static: each is installed with the static libraries it
# links, exported as demogym::<name>; their outside dependencies are found
# again by demogymConfig.cmake (docs/decisions.md "C++ package").
# Two export sets: the client (client, wire, proto, curve_keys, core: Protobuf, ZeroMQ,
# Eigen) and the jobs on top of it (jobs, policy_conversion, teachers, envs,
# learners: Bullet, HDF5, nlohmann-json), so that a program that only talks
# to a server needs and links none of the latter (docs/decisions.md
# "The client links only the wire").
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(demogym_include_dir ${CMAKE_INSTALL_INCLUDEDIR}/demogym)
set(demogym_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/demogym)

install(TARGETS demogym-server demogym RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# the server's library that the Python package runs in its own process
# (server/embedded.h; found beside the binary: PREFIX/bin -> PREFIX/<libdir>)
if(TARGET demogym_embedded)
  install(TARGETS demogym_embedded LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

# The client and the static libraries it links, lowest floor last; then the
# jobs and what they link beyond the client.
set(demogym_client_closure
  demogym_client demogym_wire demogym_proto demogym_curve_keys demogym_core)
set(demogym_jobs_closure
  demogym_jobs demogym_policy_conversion demogym_teachers demogym_envs demogym_learners)
foreach(target IN LISTS demogym_client_closure demogym_jobs_closure)
  string(REGEX REPLACE "^demogym_" "" name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
endforeach()
install(TARGETS ${demogym_client_closure} EXPORT demogymClientTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${demogym_include_dir})
install(TARGETS ${demogym_jobs_closure} EXPORT demogymJobsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${demogym_include_dir})
install(EXPORT demogymClientTargets NAMESPACE demogym:: DESTINATION ${demogym_cmake_dir})
install(EXPORT demogymJobsTargets NAMESPACE demogym:: DESTINATION ${demogym_cmake_dir})

# The headers client.h and demonstrations.h include, transitively, under their
# source paths (their includes read "core/status.h" and so on); the consumers
# of tests/packaging compile both against the installed copies alone.
set(demogym_client_headers
  clients/cpp/client.h
  clients/cpp/demonstrations.h
  core/options.h
  core/random.h
  core/spaces.h
  core/status.h
  core/trajectory.h
  envs/common/env.h
  envs/common/noise.h
  learners/mlp.h
  learners/policy_file.h)
foreach(header IN LISTS demogym_client_headers)
  get_filename_component(folder ${header} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/${header} DESTINATION ${demogym_include_dir}/${folder})
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/proto/demogym.pb.h DESTINATION ${demogym_include_dir}/proto)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/demogymConfig.cmake.in
  ${PROJECT_BINARY_DIR}/demogymConfig.cmake INSTALL_DESTINATION ${demogym_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/demogymConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/demogymConfig.cmake
              ${PROJECT_BINARY_DIR}/demogymConfigVersion.cmake
        DESTINATION ${demogym_cmake_dir})

# demogym.pc (the client) and demogym-jobs.pc (the jobs, Requires: demogym):
# paths relative to the prefix pkg-config finds them under, so one file serves
# `cmake --install --prefix P` and the .deb alike.
file(RELATIVE_PATH demogym_pc_to_prefix /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
foreach(pc demogym demogym-jobs)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/${pc}.pc.in ${PROJECT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

# The systemd unit, its ExecStart lines pointing at the installed server: the
# prefix is the one of the install (cpack's /usr, or --prefix), so the unit
# is written at install time, not at configure time.
install(CODE "
  set(unit_dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\")
  file(READ \"${PROJECT_SOURCE_DIR}/packaging/systemd/demogym-server.service\" unit)
  string(REPLACE \"ExecStart=/usr/local/bin/\" \"ExecStart=\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/\" unit \"\${unit}\")
  message(STATUS \"Installing: \${unit_dir}/demogym-server.service\")
  file(MAKE_DIRECTORY \"\${unit_dir}\")
  file(WRITE \"\${unit_dir}/demogym-server.service\" \"\${unit}\")
")

# cpack -G DEB: one package, demogym, for Debian 12 (bookworm). Depends are the
# runtime libraries the two programs link (ldd + dpkg -S); building against
# the client also needs the -dev packages, recommended.
set(CPACK_PACKAGE_NAME demogym)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR demogym)
set(CPACK_PACKAGE_CONTACT "demogym maintainers <demogym@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "Environment server (Bullet physics envs over ZeroMQ + Protobuf), CLI and C++ client")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
  "libc6 (>= 2.36), libgcc-s1, libstdc++6 (>= 12), libprotobuf32 (>= 3.21.12), libzmq5 (>= 4.3.4), libbullet3.24, libhdf5-103-1")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
  "libeigen3-dev, libprotobuf-dev, cppzmq-dev, libzmq3-dev, libbullet-dev, libhdf5-dev, nlohmann-json3-dev, pkg-config")
include(CPack)
