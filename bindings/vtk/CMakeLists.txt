# digilap for VTK: the digilap::vtkDigilap VTK module (vtkDigilapSurfaceFilter: vtkImageData →
# dual mesh vtkPolyData with normals, μ, Laplacian, heat diffusion and geodesic distance),
# installed with its CMake package digilapVTK; its CTest test and an offscreen rendering example.
#
#   cmake -S bindings/vtk -B build-vtk -DCMAKE_PREFIX_PATH=<digilap prefix>
#   cmake --build build-vtk && ctest --test-dir build-vtk
#   cmake --install build-vtk --prefix <prefix>     # lib, include/digilapVTK, lib/cmake/digilapVTK
#
# A VTK application then says find_package(digilapVTK) and links digilap::vtkDigilap like any
# VTK module. With -DDIGILAP_VTK_USE_INSTALLED=ON this project builds only the tests and the
# example, against an installed module (found through CMAKE_PREFIX_PATH).
#
# Needs VTK ≥ 9 (Debian: libvtk9-dev) and an installed digilap (find_package(digilap)). The
# rendering test needs an X display (e.g. xvfb-run) because Debian's VTK renders through GLX;
# set DIGILAP_VTK_RENDER_TEST=OFF where there is none. The ParaView plugin is ./paraview.
cmake_minimum_required(VERSION 3.16)
project(digilap_vtk VERSION 0.4.0 LANGUAGES C CXX)  # C: for find_package(MPI)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(DIGILAP_VTK_RENDER_TEST "Run the offscreen rendering example as a test (needs X)" ON)
option(DIGILAP_VTK_USE_INSTALLED "Build the tests against an installed digilapVTK module" OFF)
option(BUILD_SHARED_LIBS "Build the module as a shared library" ON)
include(GNUInstallDirs)

# Debian's VTK 9.1 exports VTK::mpi linking MPI::MPI_C without finding MPI itself.
find_package(MPI COMPONENTS C QUIET)
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonMath
  ImagingCore ImagingSources ImagingHybrid
  FiltersCore FiltersSources IOImage
  RenderingCore RenderingOpenGL2 InteractionStyle)
find_package(digilap 0.4 CONFIG REQUIRED)

if(DIGILAP_VTK_USE_INSTALLED)
  find_package(digilapVTK 0.4 CONFIG REQUIRED)
else()
  # The installed module finds libdigilap where digilap was installed.
  get_target_property(_digilap_location digilap::digilap LOCATION)
  get_filename_component(_digilap_dir "${_digilap_location}" DIRECTORY)
  list(APPEND CMAKE_INSTALL_RPATH "${_digilap_dir}")
  vtk_module_scan(
    MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Digilap/vtk.module"
    REQUEST_MODULES digilap::vtkDigilap
    PROVIDES_MODULES digilap_vtk_modules
    ENABLE_TESTS OFF)
  vtk_module_build(
    MODULES ${digilap_vtk_modules}
    PACKAGE digilapVTK
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}
    INSTALL_EXPORT digilapVTK
    INSTALL_HEADERS ON
    HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/digilapVTK"
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/digilapVTK"
    ENABLE_WRAPPING OFF)
  # The package's config: VTK and digilap first, then the module's targets and properties.
  vtk_module_export_find_packages(
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/digilapVTK"
    FILE_NAME "digilapVTK-vtk-module-find-packages.cmake"
    MODULES ${digilap_vtk_modules})
  include(CMakePackageConfigHelpers)
  configure_package_config_file(cmake/digilapVTKConfig.cmake.in
    "${CMAKE_CURRENT_BINARY_DIR}/digilapVTKConfig.cmake"
    INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/digilapVTK")
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/digilapVTKConfigVersion.cmake"
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/digilapVTKConfig.cmake"
    "${CMAKE_CURRENT_BINARY_DIR}/digilapVTKConfigVersion.cmake"
    DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/digilapVTK")
endif()

include(CTest)
if(BUILD_TESTING)
  add_executable(TestDigilapSurfaceFilter tests/TestDigilapSurfaceFilter.cxx)
  target_link_libraries(TestDigilapSurfaceFilter PRIVATE digilap::vtkDigilap digilap::digilap
    VTK::ImagingCore VTK::ImagingSources)
  target_compile_options(TestDigilapSurfaceFilter PRIVATE -Wall -Wextra)
  add_test(NAME vtk_filter COMMAND TestDigilapSurfaceFilter)

  add_executable(digilap_vtk_render examples/render_geodesic.cxx)
  target_link_libraries(digilap_vtk_render PRIVATE digilap::vtkDigilap
    VTK::CommonDataModel VTK::ImagingHybrid VTK::FiltersCore VTK::FiltersSources VTK::IOImage
    VTK::RenderingCore VTK::RenderingOpenGL2 VTK::InteractionStyle)
  vtk_module_autoinit(TARGETS digilap_vtk_render MODULES
    VTK::RenderingCore VTK::RenderingOpenGL2 VTK::InteractionStyle)
  if(DIGILAP_VTK_RENDER_TEST)
    add_test(NAME vtk_render COMMAND digilap_vtk_render "${CMAKE_CURRENT_BINARY_DIR}/vtk-geodesic.png")
  endif()
  if(DIGILAP_VTK_USE_INSTALLED)
    get_target_property(_module_location digilap::vtkDigilap LOCATION)
    message(STATUS "Testing the installed digilap::vtkDigilap: ${_module_location}")
  endif()
endif()
