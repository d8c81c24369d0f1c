cmake_minimum_required(VERSION 3.25)
project(cfk VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CFK_FIRMWARE_ONLY "Build only the firmware core and its target checks (bare-metal)" OFF)
option(CFK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CFK_REQUIRE_HOST_BUILD "Cross presets: a missing host build fails the parity tests instead of skipping them (tools/test sets it)" OFF)
option(CFK_FUZZ "Build only the libFuzzer targets (clang), everything instrumented with ASan and UBSan" OFF)
# The robots one controller's cell may hold (firmware/config.hpp kMaxRobots): a Linux controller's
# DDS cell of eight; the bare-metal image, a controller on one CAN bus, three (its RAM budget).
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set(CFK_MAX_ROBOTS 3 CACHE STRING "Robots one controller's cell may hold (kMaxRobots)")
else()
  set(CFK_MAX_ROBOTS 8 CACHE STRING "Robots one controller's cell may hold (kMaxRobots)")
endif()
add_compile_definitions(CFK_MAX_ROBOTS=${CFK_MAX_ROBOTS})
set(CFK_PRESET "host" CACHE STRING "Name of the configure preset; prefixes test names and labels them")

# Eigen is header-only; cross builds use the host's copy (fixed-size, no allocation).
find_package(Eigen3 3.3 REQUIRED NO_MODULE PATHS /usr/share/eigen3/cmake)

if(CFK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CFK_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Bit-identical arithmetic on every target: no fused multiply-add contraction (aarch64 would
# contract, x86-64 without FMA cannot), no errno side effects in sqrt, and scalar Eigen (its NEON
# kernels use FMA; alignment, and so the ABI, stays as it is).
add_compile_options(-ffp-contract=off -fno-math-errno)
add_compile_definitions(EIGEN_DONT_VECTORIZE)

# Strict warnings for the project's own code (not for tests' third-party headers).
set(CFK_STRICT_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wdouble-promotion -Werror)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # clang's -Wconversion also means -Wsign-conversion, which GCC's (the project's compilers) does not.
  list(APPEND CFK_STRICT_WARNINGS -Wno-sign-conversion)
endif()

add_subdirectory(firmware)
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  enable_language(ASM)
  add_subdirectory(hal/cortex_m7)
endif()
if(NOT CFK_FIRMWARE_ONLY)
  # Every program's command-line conventions (hal/linux/cli.hpp, header-only): defined here, as the
  # codegen is built where hal/ is not (the fuzz preset).
  add_library(cfk_cli INTERFACE)
  target_include_directories(cfk_cli INTERFACE ${PROJECT_SOURCE_DIR}/hal)
  target_compile_definitions(cfk_cli INTERFACE CFK_VERSION="${PROJECT_VERSION}")
endif()
if(NOT CFK_FIRMWARE_ONLY AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(codegen)
endif()
if(NOT CFK_FIRMWARE_ONLY)
  # nlohmann-json is one architecture-independent header; a cross build must not put the host's
  # /usr/include on its include path, so it sees the header through a folder of its own.
  if(CMAKE_CROSSCOMPILING)
    if(NOT EXISTS /usr/include/nlohmann/json.hpp)
      message(FATAL_ERROR "nlohmann-json3-dev is missing (tools/setup installs it)")
    endif()
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/json-include)
    file(CREATE_LINK /usr/include/nlohmann ${CMAKE_BINARY_DIR}/json-include/nlohmann SYMBOLIC)
    add_library(cfk_json INTERFACE)
    target_include_directories(cfk_json SYSTEM INTERFACE ${CMAKE_BINARY_DIR}/json-include)
  else()
    find_package(nlohmann_json 3 REQUIRED)
    add_library(cfk_json INTERFACE)
    target_link_libraries(cfk_json INTERFACE nlohmann_json::nlohmann_json)
  endif()

  # Checked JSON reading (hal/linux/config): the controller's config file and the planner block,
  # which the scenario reader uses too. Defined here: the fuzz preset builds host_sim without hal.
  add_library(cfk_config STATIC hal/linux/config/json_field.cpp hal/linux/config/controller_config.cpp)
  target_include_directories(cfk_config PUBLIC ${PROJECT_SOURCE_DIR}/hal)
  target_link_libraries(cfk_config PUBLIC cfk_firmware cfk_json)
  target_compile_options(cfk_config PRIVATE ${CFK_STRICT_WARNINGS})

  # Linux targets (host and aarch64): the scenario reader and cfk-controller; the simulator,
  # FCL and ODE only on the host (host_sim/CMakeLists.txt decides).
  add_subdirectory(host_sim)
  if(NOT CFK_FUZZ)
    add_subdirectory(hal)
  endif()
endif()

enable_testing()
if(CFK_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  add_subdirectory(tests)
endif()
