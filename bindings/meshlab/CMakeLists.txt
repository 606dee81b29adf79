# digilap for MeshLab 2020.09: the filter plugin libfilter_digilap.so (digital heat Laplacian
# eigenfunctions, heat diffusion and geodesic distance from the selected vertices, the
# Laplacian of a vertex attribute), built against MeshLab's own plugin interfaces.
#
#   apt-get source meshlab      # MeshLab's source (src/common, vcglib), deb-src enabled
#   cmake -S bindings/meshlab -B build-meshlab -DCMAKE_PREFIX_PATH=<digilap prefix> \
#         -DMESHLAB_SOURCE_DIR=<...>/meshlab-2020.09+dfsg1
#   cmake --build build-meshlab && ctest --test-dir build-meshlab
#   cmake --install build-meshlab --prefix /usr   # into Debian's MeshLab plugin directory
#
# Needs: Debian's meshlab (libmeshlab-common.so, meshlabserver), Qt 5 (qtbase5-dev,
# libqt5opengl5-dev, libqt5xmlpatterns5-dev), GLEW (libglew-dev), Eigen 3 and an installed
# digilap (find_package(digilap)). The plugin must see MeshLab's headers exactly as the host
# was built (MESHLAB_SCALAR=float, Qt 5): the source package of the installed version.
cmake_minimum_required(VERSION 3.16)
project(digilap_meshlab LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_AUTOMOC ON)
include(GNUInstallDirs)

set(MESHLAB_SOURCE_DIR "" CACHE PATH "MeshLab 2020.09's source tree (the directory holding src/ and vcglib/)")
if(NOT EXISTS "${MESHLAB_SOURCE_DIR}/src/common/interfaces.h")
  message(FATAL_ERROR "MESHLAB_SOURCE_DIR (${MESHLAB_SOURCE_DIR}) is not MeshLab's source tree: "
    "enable deb-src and run `apt-get source meshlab`, then pass -DMESHLAB_SOURCE_DIR=<its directory>")
endif()
if(EXISTS "${MESHLAB_SOURCE_DIR}/ML_VERSION")
  file(STRINGS "${MESHLAB_SOURCE_DIR}/ML_VERSION" MESHLAB_VERSION LIMIT_COUNT 1)
  if(NOT MESHLAB_VERSION STREQUAL "2020.09")
    message(WARNING "MeshLab source ${MESHLAB_VERSION}: this plugin is written for 2020.09's interfaces")
  endif()
endif()
set(MESHLAB_VCG_DIR "${MESHLAB_SOURCE_DIR}/vcglib" CACHE PATH "vcglib of the MeshLab source")

find_library(MESHLAB_COMMON_LIBRARY meshlab-common
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/meshlab /usr/lib/meshlab
  PATH_SUFFIXES meshlab REQUIRED)
get_filename_component(MESHLAB_LIBRARY_DIR "${MESHLAB_COMMON_LIBRARY}" DIRECTORY)
set(MESHLAB_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/meshlab/plugins" CACHE STRING
  "Where the plugin is installed, relative to the prefix (Debian's MeshLab reads lib/<arch>/meshlab/plugins)")

find_package(digilap 0.4 CONFIG REQUIRED)
find_package(Qt5 REQUIRED COMPONENTS Core Gui Widgets OpenGL Xml XmlPatterns)
find_package(GLEW REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(filter_digilap MODULE filter_digilap.cpp filter_digilap.h digilap_mesh_filters.cpp
  digilap_mesh_filters.h)
target_include_directories(filter_digilap SYSTEM PRIVATE
  "${MESHLAB_SOURCE_DIR}/src" "${MESHLAB_VCG_DIR}")
# MeshLab 2020.09 is built with float scalars: the plugin must agree or CMeshO's layout differs.
target_compile_definitions(filter_digilap PRIVATE MESHLAB_SCALAR=float)
target_link_libraries(filter_digilap PRIVATE "${MESHLAB_COMMON_LIBRARY}" digilap::digilap
  Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL Qt5::Xml Qt5::XmlPatterns GLEW::GLEW Eigen3::Eigen)
target_compile_options(filter_digilap PRIVATE -Wall -Wextra)
# The host has loaded libmeshlab-common.so already; digilap is found where it was installed.
get_target_property(_digilap_location digilap::digilap LOCATION)
get_filename_component(_digilap_dir "${_digilap_location}" DIRECTORY)
set_target_properties(filter_digilap PROPERTIES
  BUILD_RPATH "${MESHLAB_LIBRARY_DIR};${_digilap_dir}"
  INSTALL_RPATH "${MESHLAB_LIBRARY_DIR};${_digilap_dir}")
install(TARGETS filter_digilap LIBRARY DESTINATION "${MESHLAB_PLUGIN_INSTALL_DIR}")

include(CTest)
if(BUILD_TESTING)
  find_program(MESHLABSERVER meshlabserver REQUIRED)
  find_program(XVFB_RUN xvfb-run)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(_stage "${CMAKE_CURRENT_BINARY_DIR}/test-prefix")
  # The test installs the plugin into a private prefix, lays out a private MeshLab host around
  # it (meshlabserver finds plugins next to its executable) and runs meshlabserver with .mlx
  # scripts, comparing the output with digilap's C ABI (through the Python binding).
  add_test(NAME meshlab_plugin_install
    COMMAND "${CMAKE_COMMAND}" --install "${CMAKE_BINARY_DIR}" --prefix "${_stage}")
  add_test(NAME meshlab_plugin_meshlabserver
    COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
            "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_meshlab_plugin.py")
  set_tests_properties(meshlab_plugin_meshlabserver PROPERTIES
    DEPENDS meshlab_plugin_install
    ENVIRONMENT "DIGILAP_MESHLAB_PLUGIN=${_stage}/${MESHLAB_PLUGIN_INSTALL_DIR}/libfilter_digilap.so;MESHLABSERVER=${MESHLABSERVER};MESHLAB_LIBRARY_DIR=${MESHLAB_LIBRARY_DIR};XVFB_RUN=${XVFB_RUN};DIGILAP_LIBRARY=${_digilap_location};PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/../python;DIGILAP_MESHLAB_WORK=${CMAKE_CURRENT_BINARY_DIR}/test-work")
  set_tests_properties(meshlab_plugin_install meshlab_plugin_meshlabserver PROPERTIES
    FIXTURES_REQUIRED "" RUN_SERIAL TRUE)
endif()
