# Build options and the warning/sanitizer policy shared by every target.

option(PB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PB_WITH_HIDAPI "Build the hidapi (hidraw) puppet backend" ON)
option(PB_WITH_LIBUSB "Watch USB hotplug with libusb (reopens unplugged puppets at once)" ON)
option(PB_WITH_OSMESA "Build the OSMesa renderer (gui/, posebridge render)" ON)
option(PB_WERROR "Treat warnings as errors" ON)
option(PB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PB_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (Clang only)" OFF)

# pb_target_defaults(TARGET): warnings (as errors), include root, sanitizers.
function(pb_target_defaults target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(PB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
    # GCC 12 at -O3 (the Release build type) warns inside libstdc++'s own
    # inlined code: -Wrestrict in std::string's operator+ (GCC bug 105329),
    # -Wmaybe-uninitialized on a std::optional read after its has_value()
    # check (bug 80635), -Wnull-dereference in std::vector's constructor.
    # Each site was checked; they stay warnings there, not errors. -O2
    # (RelWithDebInfo, what the scripts and CI build) has none of them.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND
       CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12 AND
       CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE
        $<$<CONFIG:Release>:-Wno-error=restrict -Wno-error=maybe-uninitialized
                            -Wno-error=null-dereference>)
    endif()
  endif()
endfunction()

if(PB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

if(PB_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PB_BUILD_FUZZERS needs Clang (CXX=clang++)")
  endif()
  # Coverage for every library; the fuzzers link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
