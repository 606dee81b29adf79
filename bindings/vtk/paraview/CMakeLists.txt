# digilap for ParaView: the DigilapPlugin plugin (the vtkDigilapSurfaceFilter filter as
# "Digilap Surface" under Filters → Alphabetical), built against ParaView ≥ 5.10 (Debian:
# paraview-dev 5.11, which brings its own VTK; it cannot be installed beside libvtk9-dev).
#
#   cmake -S bindings/vtk/paraview -B build-pv -DCMAKE_PREFIX_PATH=<digilap prefix>
#   cmake --build build-pv && ctest --test-dir build-pv
#   cmake --install build-pv --prefix <prefix>   # <prefix>/lib/paraview-5.11/plugins/DigilapPlugin/
#
# Load it in ParaView (Tools → Manage Plugins → Load New…) or from pvpython/pvbatch with
# LoadPlugin("<prefix>/lib/paraview-5.11/plugins/DigilapPlugin/DigilapPlugin.so", ns=globals()).
cmake_minimum_required(VERSION 3.16)
project(digilap_paraview VERSION 0.4.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
include(GNUInstallDirs)
set(BUILD_SHARED_LIBS ON)

# Only the remoting components: all of ParaView would want Qt's development packages too.
find_package(ParaView 5.10 REQUIRED COMPONENTS RemotingCore RemotingServerManager)
find_package(digilap 0.4 CONFIG REQUIRED)
set(DIGILAP_VTK_MODULE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../Digilap")

set(DIGILAP_PARAVIEW_PLUGIN_SUBDIR
  "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins")
# The plugin finds libdigilap where it was installed (ParaView adds $ORIGIN for its own).
get_target_property(_digilap_location digilap::digilap LOCATION)
get_filename_component(_digilap_dir "${_digilap_location}" DIRECTORY)
list(APPEND CMAKE_INSTALL_RPATH "${_digilap_dir}")
list(APPEND CMAKE_BUILD_RPATH "${_digilap_dir}")

paraview_plugin_scan(
  PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin"
  PROVIDES_PLUGINS digilap_plugins
  ENABLE_BY_DEFAULT ON)
paraview_plugin_build(
  PLUGINS ${digilap_plugins}
  TARGET digilap_paraview_plugins
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "${DIGILAP_PARAVIEW_PLUGIN_SUBDIR}"
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  ADD_INSTALL_RPATHS ON
  INSTALL_HEADERS OFF
  # The proxies' HTML help would need Qt Help's development package.
  DISABLE_XML_DOCUMENTATION ON)

include(CTest)
if(BUILD_TESTING)
  find_program(PVPYTHON pvpython REQUIRED)
  find_program(XVFB_RUN xvfb-run)
  set(_stage "${CMAKE_CURRENT_BINARY_DIR}/test-prefix")
  # The test installs the plugin into a private prefix and loads it from there.
  add_test(NAME paraview_plugin_install
    COMMAND "${CMAKE_COMMAND}" --install "${CMAKE_BINARY_DIR}" --prefix "${_stage}")
  add_test(NAME paraview_plugin_pvpython
    COMMAND "${PVPYTHON}" --force-offscreen-rendering
            "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_paraview_plugin.py")
  set_tests_properties(paraview_plugin_install paraview_plugin_pvpython PROPERTIES RUN_SERIAL TRUE)
  set_tests_properties(paraview_plugin_pvpython PROPERTIES
    DEPENDS paraview_plugin_install
    ENVIRONMENT "DIGILAP_PARAVIEW_PLUGIN=${_stage}/${CMAKE_INSTALL_LIBDIR}/${DIGILAP_PARAVIEW_PLUGIN_SUBDIR}/DigilapPlugin/DigilapPlugin.so;DIGILAP_LIBRARY=${_digilap_location};PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/../../python")
endif()
