find_package(GTest REQUIRED)
include(GoogleTest)

# Where the third-party conformance data lives (../shared/data next to the
# repository). Tests skip with a message when it is absent.
set(PB_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Third-party conformance data (read-only, never copied)")

# pb_add_test(NAME SOURCES... LIBS...): one executable per test file.
function(pb_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    PB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PB_SHARED_DATA="${PB_SHARED_DATA}"
    PB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  pb_target_defaults(${name})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  set(env "")
  if(PB_SANITIZE)
    # Leaks inside Mesa's OSMesa are known and bounded (tests/lsan.supp).
    set(env ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT 300 ${env})
endfunction()

add_subdirectory(core)
add_subdirectory(protocols)
add_subdirectory(devices)
add_subdirectory(simulators)
if(PB_WITH_OSMESA)
  add_subdirectory(gui)
endif()
add_subdirectory(cli)
