# digilap for VTK: the vtkDigilapSurfaceFilter library (vtkImageData → dual mesh vtkPolyData
# with normals, μ, Laplacian, heat diffusion and geodesic distance), its CTest test and an
# offscreen rendering example.
#
#   cmake -S bindings/vtk -B build-vtk -DCMAKE_PREFIX_PATH=<digilap prefix>
#   cmake --build build-vtk && ctest --test-dir build-vtk
#
# Needs VTK ≥ 9 (Debian: libvtk9-dev) and an installed digilap (find_package(digilap)).
# The rendering test needs an X display (e.g. xvfb-run) because Debian's VTK renders through
# GLX; set DIGILAP_VTK_RENDER_TEST=OFF where there is none.
cmake_minimum_required(VERSION 3.16)
project(digilap_vtk LANGUAGES C CXX)  # C: for find_package(MPI)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(DIGILAP_VTK_RENDER_TEST "Run the offscreen rendering example as a test (needs X)" ON)

find_package(digilap 0.1 CONFIG REQUIRED)
# Debian's VTK 9.1 exports VTK::mpi linking MPI::MPI_C without finding MPI itself.
find_package(MPI COMPONENTS C QUIET)
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonMath
  ImagingCore ImagingSources ImagingHybrid
  FiltersCore FiltersSources IOImage
  RenderingCore RenderingOpenGL2 InteractionStyle)

add_library(digilap_vtk vtkDigilapSurfaceFilter.cxx)
target_include_directories(digilap_vtk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(digilap_vtk
  PUBLIC VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel
  PRIVATE digilap::digilap VTK::CommonMath)
target_compile_options(digilap_vtk PRIVATE -Wall -Wextra)

include(CTest)
if(BUILD_TESTING)
  add_executable(TestDigilapSurfaceFilter tests/TestDigilapSurfaceFilter.cxx)
  target_link_libraries(TestDigilapSurfaceFilter PRIVATE digilap_vtk digilap::digilap
    VTK::ImagingCore VTK::ImagingSources)
  target_compile_options(TestDigilapSurfaceFilter PRIVATE -Wall -Wextra)
  add_test(NAME vtk_filter COMMAND TestDigilapSurfaceFilter)
endif()

add_executable(digilap_vtk_render examples/render_geodesic.cxx)
target_link_libraries(digilap_vtk_render PRIVATE digilap_vtk
  VTK::CommonDataModel VTK::ImagingHybrid VTK::FiltersCore VTK::FiltersSources VTK::IOImage
  VTK::RenderingCore VTK::RenderingOpenGL2 VTK::InteractionStyle)
vtk_module_autoinit(TARGETS digilap_vtk_render MODULES
  VTK::RenderingCore VTK::RenderingOpenGL2 VTK::InteractionStyle)
if(BUILD_TESTING AND DIGILAP_VTK_RENDER_TEST)
  add_test(NAME vtk_render COMMAND digilap_vtk_render "${CMAKE_CURRENT_BINARY_DIR}/vtk-geodesic.png")
endif()
