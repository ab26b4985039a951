# The ParaView plugin's tests: pvpython and pvbatch scripts that load ProjectedHexahedra.so
# and render through the representation (TestRepresentation.py), pvbatch on two MPI ranks
# (TestParallel.py), a client-server session (TestClientServer.py), the GUI (TestGUI.py)
# and the README's example (readme_paraview.py). The whole CTest run is under xvfb-run (see the Makefile):
# pvbatch aborts without a display. Return code 125 skips.
find_program(PHX_PVPYTHON pvpython)
find_program(PHX_PVBATCH pvbatch)
find_program(PHX_MPIEXEC mpiexec)
set(phx_plugin_env
  "PYTHONPATH=${PHX_TEST_PYTHONPATH}:${PROJECT_SOURCE_DIR}/Testing/Python:${CMAKE_CURRENT_SOURCE_DIR}"
  "PHX_PLUGIN=${PHX_PLUGIN_FILE}"
  "PHX_TOOL=$<TARGET_FILE:phx_cli>"
  "PHX_DATA_DIR=${PHX_DATA_DIR}"
  "PHX_BASELINE_DIR=${PROJECT_SOURCE_DIR}/Testing/Data/Baseline")

function(phx_plugin_test name)
  set(dir "${CMAKE_CURRENT_BINARY_DIR}/${name}")
  file(MAKE_DIRECTORY "${dir}")
  add_test(NAME ${name} COMMAND ${ARGN} WORKING_DIRECTORY "${dir}")
  set_tests_properties(${name} PROPERTIES
    SKIP_RETURN_CODE 125 TIMEOUT 300
    FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:;Segmentation fault"
    ENVIRONMENT "${phx_plugin_env};PHX_TEMP=${dir}")
endfunction()

foreach(case IN ITEMS combustor cgns shell badinput version offered lod)
  foreach(exe IN ITEMS pvpython pvbatch)
    string(TOUPPER "${exe}" EXE)
    if(PHX_${EXE})
      phx_plugin_test(plugin.${exe}.${case}
        ${PHX_${EXE}} ${CMAKE_CURRENT_SOURCE_DIR}/TestRepresentation.py ${case})
    endif()
  endforeach()
endforeach()

# MPI ranks, pvbatch --symmetric (every rank runs the script; --oversubscribe: more ranks
# than cores). Absorption on 2 ranks; the order-dependent models on 2, 3 and 4 (the
# distributed exact order, TestParallel.py). OpenMPI refuses root without its two
# variables; they change nothing for other users.
if(PHX_PVBATCH AND PHX_MPIEXEC)
  foreach(run IN ITEMS absorption:2 emission:2 emission:3 emission:4 multiblock:3)
    string(REPLACE ":" ";" parts "${run}")
    list(GET parts 0 model)
    list(GET parts 1 ranks)
    set(name plugin.mpi.${model})
    if(NOT model STREQUAL "absorption")
      set(name plugin.mpi.${model}.${ranks})
    endif()
    phx_plugin_test(${name}
      ${PHX_MPIEXEC} --oversubscribe -n ${ranks} ${PHX_PVBATCH} --symmetric
      ${CMAKE_CURRENT_SOURCE_DIR}/TestParallel.py ${model})
    set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    set_tests_properties(${name} PROPERTIES
      PASS_REGULAR_EXPRESSION "TestParallel: passed"
      FAIL_REGULAR_EXPRESSION "FAIL:;ERR\\|;Segmentation fault")
  endforeach()
endif()

# A client-server session: pvpython connected to a pvserver it starts.
if(PHX_PVPYTHON)
  phx_plugin_test(plugin.clientserver ${PHX_PVPYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/TestClientServer.py)
endif()

# The GUI: paraview --script, a screenshot of it (needs /usr/bin/python3 with PIL).
phx_plugin_test(plugin.gui /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/TestGUI.py)

# The README's ParaView example, run as it stands (but for the paths) in pvbatch.
if(PHX_PVBATCH)
  phx_plugin_test(readme.paraview
    ${PHX_PVBATCH} ${CMAKE_CURRENT_SOURCE_DIR}/readme_paraview.py ${PROJECT_SOURCE_DIR}/README.md)
endif()
