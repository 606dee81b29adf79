# digilap: builds the Rust library with cargo (offline by default: run `cargo fetch` once) and
# provides digilap::digilap (shared, SONAME libdigilap.so.<major>) and digilap::digilap_static,
# the examples (CTest), and an install with digilapConfig.cmake, digilapConfigVersion.cmake and
# digilap.pc.
cmake_minimum_required(VERSION 3.16)

# The version comes from Cargo.toml (the single source of truth).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" _digilap_version_line
     REGEX "^version = \"[0-9]+\\.[0-9]+\\.[0-9]+\"" LIMIT_COUNT 1)
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" _digilap_version "${_digilap_version_line}")
project(digilap VERSION ${_digilap_version} LANGUAGES C CXX)
# The SONAME's version (crates/digilap-capi/build.rs has the same rule): the minor for 0.x
# releases, each of which may change the ABI, the major from 1.0 on.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(DIGILAP_SOVERSION "0.${PROJECT_VERSION_MINOR}")
else()
  set(DIGILAP_SOVERSION "${PROJECT_VERSION_MAJOR}")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(CTest)

option(DIGILAP_CARGO_OFFLINE "Build with cargo --offline (no network)" ON)
option(DIGILAP_BUILD_EXAMPLES "Build and test the C and C++ examples" ON)
option(DIGILAP_BUILD_VALIDATION "Build the CGAL/OpenMesh validation tests (development)" OFF)
option(DIGILAP_BUILD_TESTS "Build and test the C ABI test program (tests/c)" ON)
# Several build trees (e.g. the sanitizer builds) can share one cargo output directory.
set(DIGILAP_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo" CACHE PATH
    "Cargo's target directory for the Rust library")
find_program(CARGO_EXECUTABLE cargo REQUIRED)
find_package(Threads REQUIRED)

set(_cargo_dir "${DIGILAP_CARGO_TARGET_DIR}")
set(_cargo_out "${_cargo_dir}/release")
set(_cargo_flags build --release -p digilap-capi --locked)
if(DIGILAP_CARGO_OFFLINE)
  list(APPEND _cargo_flags --offline)
endif()
set(_shared "${_cargo_out}/libdigilap.so")
set(_static "${_cargo_out}/libdigilap.a")
# A target, not an output rule: cargo runs on every build (it is incremental itself), so a
# reused build tree never links a stale library after the Rust sources change.
add_custom_target(digilap_cargo ALL
  COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${_cargo_dir}"
          "${CARGO_EXECUTABLE}" ${_cargo_flags}
  # The SONAME's name, so that build-tree executables find the library through their RPATH.
  COMMAND ${CMAKE_COMMAND} -E create_symlink libdigilap.so
          "${_cargo_out}/libdigilap.so.${DIGILAP_SOVERSION}"
  BYPRODUCTS "${_shared}" "${_static}"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "cargo build --release -p digilap-capi (libdigilap)"
  USES_TERMINAL
  VERBATIM)

# Native libraries the Rust standard library needs when linked statically.
set(_digilap_static_deps Threads::Threads ${CMAKE_DL_LIBS} m)

add_library(digilap SHARED IMPORTED GLOBAL)
set_target_properties(digilap PROPERTIES
  IMPORTED_LOCATION "${_shared}"
  IMPORTED_SONAME "libdigilap.so.${DIGILAP_SOVERSION}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include")
add_dependencies(digilap digilap_cargo)
add_library(digilap::digilap ALIAS digilap)

add_library(digilap_static STATIC IMPORTED GLOBAL)
set_target_properties(digilap_static PROPERTIES
  IMPORTED_LOCATION "${_static}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include"
  INTERFACE_LINK_LIBRARIES "${_digilap_static_deps}")
add_dependencies(digilap_static digilap_cargo)
add_library(digilap::digilap_static ALIAS digilap_static)

if(DIGILAP_BUILD_EXAMPLES AND BUILD_TESTING)
  set(_data "${CMAKE_CURRENT_SOURCE_DIR}/data")
  foreach(_example sphere_convergence bunny)
    add_executable(example_c_${_example} examples/c/${_example}.c)
    target_link_libraries(example_c_${_example} PRIVATE digilap::digilap m)
    set_target_properties(example_c_${_example} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
    add_test(NAME example_c_${_example} COMMAND example_c_${_example} "${_data}/bunny-32.vol")
    add_executable(example_cpp_${_example} examples/cpp/${_example}.cpp)
    target_link_libraries(example_cpp_${_example} PRIVATE digilap::digilap_static)
    set_target_properties(example_cpp_${_example} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
    add_test(NAME example_cpp_${_example} COMMAND example_cpp_${_example} "${_data}/bunny-32.vol")
  endforeach()
  # Progress bar and cancellation: the whole run, and the eigenpairs cancelled after 0.2 s
  # (fails unless the library stops within 0.5 s of the request).
  add_executable(example_c_progress examples/c/progress.c)
  target_link_libraries(example_c_progress PRIVATE digilap::digilap)
  set_target_properties(example_c_progress PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
  target_compile_options(example_c_progress PRIVATE -Wall -Wextra -Werror)
  add_test(NAME example_c_progress COMMAND example_c_progress "${_data}/bunny-64.vol")
  add_test(NAME example_c_progress_cancel
    COMMAND example_c_progress "${_data}/bunny-64.vol" 0.2)
endif()

if(DIGILAP_BUILD_TESTS AND BUILD_TESTING)
  # Every C ABI function with NULL, wrong lengths, NaN and bad enum values, then the pipeline.
  add_executable(abi_test tests/c/abi_test.c)
  target_link_libraries(abi_test PRIVATE digilap::digilap m)
  set_target_properties(abi_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
  target_compile_options(abi_test PRIVATE -Wall -Wextra -Werror)
  add_test(NAME abi_test COMMAND abi_test)
  set_tests_properties(abi_test PROPERTIES
    ENVIRONMENT "DIGILAP_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
endif()

if(DIGILAP_BUILD_VALIDATION AND BUILD_TESTING)
  add_subdirectory(validation)
endif()

# Install: the shared library as libdigilap.so.X.Y.Z with the SONAME and development links.
set(_real "libdigilap.so.${PROJECT_VERSION}")
set(_soname "libdigilap.so.${DIGILAP_SOVERSION}")
install(FILES "${_shared}" DESTINATION "${CMAKE_INSTALL_LIBDIR}" RENAME "${_real}"
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                    WORLD_READ WORLD_EXECUTE)
install(CODE "
  execute_process(COMMAND \${CMAKE_COMMAND} -E create_symlink ${_real} ${_soname}
                  WORKING_DIRECTORY \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}\")
  execute_process(COMMAND \${CMAKE_COMMAND} -E create_symlink ${_soname} libdigilap.so
                  WORKING_DIRECTORY \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}\")")
install(FILES "${_static}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES include/digilap.h include/digilap.hpp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")

set(_config_dir "${CMAKE_INSTALL_LIBDIR}/cmake/digilap")
configure_package_config_file(cmake/digilapConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/digilapConfig.cmake"
  INSTALL_DESTINATION "${_config_dir}"
  PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/digilapConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/digilapConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/digilapConfigVersion.cmake"
        DESTINATION "${_config_dir}")
configure_file(cmake/digilap.pc.in "${CMAKE_CURRENT_BINARY_DIR}/digilap.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/digilap.pc"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
