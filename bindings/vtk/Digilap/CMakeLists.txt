# The digilap::vtkDigilap VTK module (vtkDigilapSurfaceFilter over digilap's C ABI), built by
# vtk_module_build (../CMakeLists.txt, against VTK) or by paraview_add_plugin (../paraview/,
# against ParaView's VTK). digilap itself is found here so that the module's installed CMake
# package finds it again for its users.
vtk_module_find_package(PACKAGE digilap VERSION 0.4 CONFIG_MODE)
vtk_module_add_module(digilap::vtkDigilap CLASSES vtkDigilapSurfaceFilter)
vtk_module_link(digilap::vtkDigilap PRIVATE digilap::digilap)
vtk_module_compile_options(digilap::vtkDigilap PRIVATE -Wall -Wextra)
