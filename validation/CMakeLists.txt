# Validation against CGAL 5.5 and OpenMesh 9 (development only; DIGILAP_BUILD_VALIDATION=ON).
# Debian: libcgal-dev libeigen3-dev libopenmesh-dev.
find_package(CGAL 5.5 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# CGAL puts its own FindOpenMesh.cmake on the module path: ask for the package's config file.
find_package(OpenMesh REQUIRED CONFIG)

add_library(digilap_reference STATIC cpp/reference.cpp)
target_include_directories(digilap_reference PUBLIC cpp)
target_link_libraries(digilap_reference PUBLIC CGAL::CGAL Eigen3::Eigen OpenMeshCore)
set_target_properties(digilap_reference PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                                                   POSITION_INDEPENDENT_CODE ON)

add_executable(validate_cotan validate_cotan.cpp)
target_link_libraries(validate_cotan PRIVATE digilap_reference digilap::digilap)
set_target_properties(validate_cotan PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)

set(_data "${CMAKE_CURRENT_SOURCE_DIR}/../data")
add_test(NAME validate_cotan_sphere COMMAND validate_cotan sphere 0.05)
add_test(NAME validate_cotan_torus COMMAND validate_cotan "torus:R=1,r=0.4" 0.04)
add_test(NAME validate_cotan_bunny64 COMMAND validate_cotan "${_data}/bunny-64.vol")

# Real marching-cubes surfaces (vtkMarchingCubes, interpolated vertices) as a caller's mesh.
find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel FiltersCore ImagingGeneral)
if(VTK_FOUND)
  add_executable(validate_marching_cubes validate_marching_cubes.cpp)
  target_link_libraries(validate_marching_cubes PRIVATE digilap_reference digilap::digilap
                                                        ${VTK_LIBRARIES})
  set_target_properties(validate_marching_cubes PROPERTIES CXX_STANDARD 17
                                                           CXX_STANDARD_REQUIRED ON)
  vtk_module_autoinit(TARGETS validate_marching_cubes MODULES ${VTK_LIBRARIES})
  add_test(NAME validate_marching_cubes_sphere COMMAND validate_marching_cubes sphere)
  add_test(NAME validate_marching_cubes_bunny64
           COMMAND validate_marching_cubes "${_data}/bunny-64.vol")
else()
  message(STATUS "VTK not found: the marching-cubes validation is not built")
endif()
