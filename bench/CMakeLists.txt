# bench/: Google Benchmark suites, with peers linked side by side. Only
# built with -DPB_BUILD_BENCH=ON (off by default, so neither the default
# build nor CI needs Orocos KDL), and never part of ctest. bench/run.sh
# builds and runs them and rewrites the tables in docs/benchmarks.md.
#   pb_puppet_bench      the tangible-puppet input path (issue #5): a 20-joint
#                        puppet's reports through decode, calibration, One Euro
#                        filter and FK, per frame; replay throughput
#   pb_touch_bench       the multitouch input path: a scripted two-handed
#                        session's evdev events through the frame assembler,
#                        the gesture mapper and IK, per touch frame; frames/s
#   pb_kinematics_bench  our IK solvers beside Orocos KDL on one 7-DOF arm,
#                        and the key-pose interpolators over a 60 fps hour
#   pb_collada_bench     COLLADA import and export (issue #4) beside assimp
#                        and pugixml's bare parse, on the same bytes
# All need libbenchmark-dev (pb_touch_bench nothing else); pb_kinematics_bench also needs
# liborocos-kdl-dev and pb_collada_bench libassimp-dev
# (scripts/install-deps.sh --bench installs them). Each is skipped with a
# message when its peer is missing.

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "bench/ skipped: it needs Google Benchmark; run scripts/install-deps.sh --bench")
  return()
endif()

add_executable(pb_puppet_bench puppet_bench.cc)
target_link_libraries(pb_puppet_bench PRIVATE pb_simulators pb_devices pb_core
                                              benchmark::benchmark)
target_compile_definitions(pb_puppet_bench PRIVATE
  PB_BENCH_BUILD_INFO="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}")
pb_target_defaults(pb_puppet_bench)

add_executable(pb_touch_bench touch_bench.cc)
target_link_libraries(pb_touch_bench PRIVATE pb_devices pb_core benchmark::benchmark)
target_compile_definitions(pb_touch_bench PRIVATE
  PB_BENCH_BUILD_INFO="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}")
pb_target_defaults(pb_touch_bench)

find_package(assimp QUIET)
if(assimp_FOUND)
  # The real files it also measures live outside the repository, as for
  # the conformance tests (tests/CMakeLists.txt); --data= overrides.
  if(NOT DEFINED PB_SHARED_DATA)
    set(PB_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data")
  endif()
  add_executable(pb_collada_bench collada_bench.cc)
  target_link_libraries(pb_collada_bench PRIVATE pb_core pugixml::pugixml assimp::assimp
                                                 benchmark::benchmark)
  target_compile_definitions(pb_collada_bench PRIVATE
    PB_BENCH_SHARED_DATA="${PB_SHARED_DATA}"
    PB_BENCH_BUILD_INFO="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}")
  pb_target_defaults(pb_collada_bench)
else()
  message(STATUS "bench/: pb_collada_bench skipped: it needs assimp (libassimp-dev); "
                 "run scripts/install-deps.sh --bench")
endif()

find_package(orocos_kdl QUIET)
if(NOT orocos_kdl_FOUND)
  message(STATUS "bench/: pb_kinematics_bench skipped: it needs Orocos KDL; "
                 "run scripts/install-deps.sh --bench")
  return()
endif()

# The solvers behind core/kinematics/ik_solver.h are measured once pb_core
# defines MakeIkSolver(); until then the benchmark runs KDL alone and says so.
set(PB_BENCH_HAVE_IK_SOLVERS 0)
get_target_property(_pb_core_sources pb_core SOURCES)
foreach(_source IN LISTS _pb_core_sources)
  set(_path "${PROJECT_SOURCE_DIR}/core/${_source}")
  if(_source MATCHES "\\.cc$" AND EXISTS "${_path}")
    file(STRINGS "${_path}" _hits REGEX "MakeIkSolver\\(std::string_view")
    if(_hits)
      set(PB_BENCH_HAVE_IK_SOLVERS 1)
    endif()
  endif()
endforeach()
if(NOT PB_BENCH_HAVE_IK_SOLVERS)
  message(STATUS "bench/: pb_core has no MakeIkSolver() yet; measuring KDL only")
endif()

add_executable(pb_kinematics_bench kinematics_bench.cc bench_arm.cc kdl_arm.cc)
target_include_directories(pb_kinematics_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(pb_kinematics_bench SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(pb_kinematics_bench PRIVATE pb_core benchmark::benchmark
                                                  ${orocos_kdl_LIBRARIES})
target_compile_definitions(pb_kinematics_bench PRIVATE
  PB_BENCH_HAVE_IK_SOLVERS=${PB_BENCH_HAVE_IK_SOLVERS}
  PB_BENCH_KDL_VERSION="${orocos_kdl_VERSION}"
  PB_BENCH_BUILD_INFO="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}")
pb_target_defaults(pb_kinematics_bench)
if(PB_SANITIZE)
  # Under ASan, Eigen switches to its own aligned allocator; Debian's KDL is
  # built without it, and KDL then frees with free() what the benchmark's
  # Eigen instantiations allocated (a bad free). Keep the system allocator,
  # as KDL has it.
  target_compile_definitions(pb_kinematics_bench PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
