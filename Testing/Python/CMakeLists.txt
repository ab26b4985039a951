# Python tests of the module: the package `projected_hexahedra` used next to `vtkmodules`,
# with /usr/bin/python3 (ParaView's or Debian's VTK as its system vtkmodules).
#
# Plain add_test rather than vtk_add_test_python: VTK's macro passes --enable-bt, which
# /usr/bin/python3 rejects (DESIGN.md, "Python tests"). The tests render in a VTK window;
# the whole CTest run is under xvfb-run (see the Makefile). Return code 125 skips.
#
# Needs PHX_TEST_PYTHONPATH (the build's lib/python3/dist-packages and, with another VTK,
# its vtkmodules; cmake/phx_vtk_module.cmake)
# and PHX_DATA_DIR (shared/data, Testing/Tools/CMakeLists.txt).
set(phx_python_env
  "PYTHONPATH=${PHX_TEST_PYTHONPATH}"
  "PHX_TOOL=$<TARGET_FILE:phx_cli>"
  "PHX_DATA_DIR=${PHX_DATA_DIR}"
  # ipykernel's debugger warns about frozen modules on Python 3.11 at every kernel start.
  "PYDEVD_DISABLE_FILE_VALIDATION=1")

# The mapper against phx's reference ray caster, its statistics and a missing array.
add_test(NAME python.mapper
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/TestMapper.py
          $<TARGET_FILE:phx_cli> ${PHX_DATA_DIR})
set_tests_properties(python.mapper PROPERTIES
  SKIP_RETURN_CODE 125 TIMEOUT 600
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  ENVIRONMENT "${phx_python_env}")

# projected_hexahedra.render_statistics (Module/Python): field data of every shape against
# the dict written out by hand, and a real frame's statistics against its field data.
add_test(NAME python.render_statistics
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/TestRenderStatistics.py)
set_tests_properties(python.render_statistics PROPERTIES
  SKIP_RETURN_CODE 125 TIMEOUT 120
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  ENVIRONMENT "${phx_python_env}")

# The README's Python example, executed: quickstart.ipynb (stored without outputs). The
# kernel is "python3", which Debian's python3-ipykernel points at /usr/bin/python3; it runs
# in the notebook's folder and inherits the environment. The executed copy is written to
# the build folder.
find_program(PHX_JUPYTER jupyter)
if(PHX_JUPYTER)
  add_test(NAME python.quickstart
    COMMAND ${PHX_JUPYTER} nbconvert --to notebook --execute
            --ExecutePreprocessor.timeout=600 --ExecutePreprocessor.kernel_name=python3
            --output ${CMAKE_CURRENT_BINARY_DIR}/quickstart.executed.ipynb
            ${CMAKE_CURRENT_SOURCE_DIR}/quickstart.ipynb)
  set_tests_properties(python.quickstart PROPERTIES
    SKIP_RETURN_CODE 125 TIMEOUT 600
    FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
    ENVIRONMENT "${phx_python_env}")
else()
  message(WARNING "jupyter not found (Debian: jupyter-nbconvert python3-ipykernel): "
                  "the test python.quickstart is not registered")
endif()

# The README's short Python example, run as it stands.
add_test(NAME readme.python
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_python.py
          ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(readme.python PROPERTIES
  TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  ENVIRONMENT "${phx_python_env}")

# The levels of detail on the combustor's density: levels 2 and 4 within 0.05 RMSE of the
# full frame, and level 4 equal to a lattice with averaged point data built with numpy.
add_test(NAME python.lod_combustor
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/TestLevelOfDetailCombustor.py ${PHX_DATA_DIR})
set_tests_properties(python.lod_combustor PROPERTIES
  SKIP_RETURN_CODE 125 TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  ENVIRONMENT "${phx_python_env}")
