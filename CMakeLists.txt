cmake_minimum_required(VERSION 3.25)
project(posebridge VERSION 0.1.0 LANGUAGES CXX)

# posebridge: tangible puppets and multitouch screens as input for 3D pose
# annotation. One library per top-level folder; dependencies point one way:
#   core <- protocols <- devices <- simulators <- cli, core <- gui <- cli
# See ../shared/DESIGN.md (architecture) and README.md (quick start).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PbOptions)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(pugixml REQUIRED)
find_package(FastFloat REQUIRED)  # exact, fast number parsing (COLLADA arrays)
find_package(tl-expected REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)  # libinput record files (protocols/evdev)
find_package(PkgConfig REQUIRED)
# liblo reads OSC messages for the TUIO decoder (protocols/tuio).
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
# libevdev reads touchscreens (devices/evdev_touch_device) and describes
# replayed ones the same way.
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)

if(PB_WITH_HIDAPI)
  pkg_check_modules(HIDAPI IMPORTED_TARGET hidapi-hidraw)
  if(NOT HIDAPI_FOUND)
    message(STATUS "hidapi-hidraw not found: the hid: backend is disabled")
    set(PB_WITH_HIDAPI OFF)
  endif()
endif()

if(PB_WITH_LIBUSB)
  pkg_check_modules(LIBUSB IMPORTED_TARGET libusb-1.0)
  if(NOT LIBUSB_FOUND)
    message(STATUS "libusb-1.0 not found: unplugged puppets are reopened by periodic retries only")
    set(PB_WITH_LIBUSB OFF)
  endif()
endif()

# The renderer (gui/): OSMesa for headless images, libpng to save them.
if(PB_WITH_OSMESA)
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
  find_package(PNG)
  if(NOT OSMESA_FOUND OR NOT PNG_FOUND)
    message(STATUS "OSMesa or libpng not found: `posebridge render` is disabled "
                   "(install libosmesa6-dev libpng-dev)")
    set(PB_WITH_OSMESA OFF)
  endif()
endif()

add_subdirectory(core)
add_subdirectory(protocols)
add_subdirectory(devices)
add_subdirectory(simulators)
if(PB_WITH_OSMESA)
  add_subdirectory(gui)
endif()
add_subdirectory(cli)

if(PB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Benchmarks (bench/, needs Google Benchmark and Orocos KDL): off by default
# and never part of ctest; bench/run.sh turns them on (docs/benchmarks.md).
option(PB_BUILD_BENCH "Build the benchmarks in bench/ (Google Benchmark, Orocos KDL)" OFF)
if(PB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(PB_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
