# The ParaView plugin: the digilap::vtkDigilap module, built here against ParaView's own VTK
# (wrapped for ParaView's client-server layer) with its server-manager proxy.
paraview_add_plugin(DigilapPlugin
  VERSION "${PROJECT_VERSION}"
  MODULES digilap::vtkDigilap
  MODULE_FILES "${DIGILAP_VTK_MODULE_DIR}/vtk.module"
  SERVER_MANAGER_XML DigilapSurfaceFilter.xml)
