# test_io: phx_vtkio's readers on the real files in shared/data (see its README.md) and on
# bad inputs written under /tmp. Skips (code 77) when the data directory is missing.
set(PHX_DATA_DIR ${CMAKE_SOURCE_DIR}/../shared/data CACHE PATH
  "Directory of the curvilinear-grid test data (shared/data)")

add_executable(test_io test_io.cxx)
target_compile_options(test_io PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_io PRIVATE phx_vtkio)
set_target_properties(test_io PROPERTIES LINKER_LANGUAGE CXX)

add_test(NAME io_readers COMMAND test_io ${PHX_DATA_DIR})
set_tests_properties(io_readers PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# io.xml_deferral: .vts files with appended data read under the expat of the process, with
# or without reparse deferral (tools/phx_xml_reader.h); it prints which case ran. Each
# directory of PHX_TEST_EXPAT_DIRS (holding another libexpat.so.1 with deferral, e.g. one
# unpacked from a newer libexpat1 package) adds io.xml_deferral.N, run with it first on
# LD_LIBRARY_PATH and required to have deferral.
add_executable(test_xml_deferral test_xml_deferral.cxx)
target_compile_options(test_xml_deferral PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_xml_deferral PRIVATE phx_vtkio phx_vtkxml phx_check ${CMAKE_DL_LIBS})
add_test(NAME io.xml_deferral COMMAND test_xml_deferral ${PHX_DATA_DIR} $<TARGET_FILE:phx_cli>)
set_tests_properties(io.xml_deferral PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
set(PHX_TEST_EXPAT_DIRS "" CACHE STRING
  "Directories each holding a libexpat.so.1 with reparse deferral, for io.xml_deferral.N")
set(_phx_n 0)
foreach(_phx_dir IN LISTS PHX_TEST_EXPAT_DIRS)
  math(EXPR _phx_n "${_phx_n} + 1")
  add_test(NAME io.xml_deferral.${_phx_n}
    COMMAND test_xml_deferral ${PHX_DATA_DIR} $<TARGET_FILE:phx_cli> --require-deferral)
  set_tests_properties(io.xml_deferral.${_phx_n} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
    ENVIRONMENT "LD_LIBRARY_PATH=${_phx_dir}")
endforeach()

# test_realdata: the core's properties (tiling, exact thickness on the axis-aligned office
# grid in every camera-button view, counted fallbacks) on every cell of real grids.
add_executable(test_realdata test_realdata.c)
target_compile_options(test_realdata PRIVATE ${PHX_WARNINGS})
target_link_libraries(test_realdata PRIVATE phx_vtkio phx_check)
set_target_properties(test_realdata PROPERTIES LINKER_LANGUAGE CXX)
add_test(NAME core.realdata COMMAND test_realdata ${PHX_DATA_DIR})
set_tests_properties(core.realdata PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The phx tool's contract: JSON counts add up; bad usage and bad files exit 2 with one line.
add_test(NAME phx.cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:phx_cli>
                              ${PHX_DATA_DIR})

# test_image: phx_image's round trips, row order per format, error lines, compare().
add_executable(test_image test_image.c)
target_compile_options(test_image PRIVATE ${PHX_WARNINGS})
target_compile_definitions(test_image PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(test_image PRIVATE phx_image OpenEXR::OpenEXRCore PNG::PNG)
add_test(NAME image.io COMMAND test_image)
set_tests_properties(image.io PROPERTIES TIMEOUT 120)

# phx render (reference method) and phx compare end to end.
add_test(NAME phx.render COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_render.sh $<TARGET_FILE:phx_cli>
                                 ${PHX_DATA_DIR})

# --method auto on the combustor against the reference (accuracy, counts, bad tolerances).
add_test(NAME phx.auto COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_auto.sh $<TARGET_FILE:phx_cli>
                               ${PHX_DATA_DIR})
set_tests_properties(phx.auto PROPERTIES SKIP_RETURN_CODE 77)

# --model tf on the combustor and the LOX post: stored float statistics (determinism),
# thread invariance, not blank, face-model difference (Testing/Data/tf_renders.json).
add_test(NAME phx.tf_renders COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_tf_renders.py
                                     $<TARGET_FILE:phx_cli> ${PHX_DATA_DIR})
set_tests_properties(phx.tf_renders PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The visibility order on real grids against the reference's rays (centroid vs MPVO).
add_executable(test_sort_realdata test_sort_realdata.c)
target_compile_options(test_sort_realdata PRIVATE ${PHX_WARNINGS})
target_link_libraries(test_sort_realdata PRIVATE phx_vtkio phx_check)
set_target_properties(test_sort_realdata PROPERTIES LINKER_LANGUAGE CXX)
add_test(NAME sort.realdata COMMAND test_sort_realdata ${PHX_DATA_DIR})
set_tests_properties(sort.realdata PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The README's command-line example, run as it stands; the rules of README.md and docs/.
add_test(NAME readme.cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_cli.py
                                 ${PROJECT_SOURCE_DIR}/README.md $<TARGET_FILE:phx_cli> ${PHX_DATA_DIR})
set_tests_properties(readme.cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME docs.links COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_docs.py ${PROJECT_SOURCE_DIR})
# The tool's conventions: --help per verb from the same option tables as the parser
# (read from tools/), --opt=value, one-line errors, JSON without repeated keys, unwritable
# outputs, missing arrays, the render defaults.
add_test(NAME phx.conventions COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_conventions.py
                                      $<TARGET_FILE:phx_cli> ${CMAKE_SOURCE_DIR}/tools ${PHX_DATA_DIR})
set_tests_properties(phx.conventions PROPERTIES TIMEOUT 600)

# phx.hostile: tiny files whose headers claim huge grids (.vts extents and components,
# PLOT3D grid counts and dimensions, legacy POINTS and DIMENSIONS, .gz), read under a 2 GB
# address-space limit: each must fail within seconds with one line; and --max-memory.
# And a real file damaged so that VTK's PLOT3D reader fails an assertion: one line, exit 2.
# Valid files VTK 9.2 misread: a legacy .vtk with an array named field_1 (its information
# pass crashed), a .p3d and a .p3d.gz named bare, relative and absolute (names resolved
# against the .p3d's folder).
add_test(NAME phx.hostile COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_hostile.py
                                  $<TARGET_FILE:phx_cli> ${PHX_DATA_DIR})
set_tests_properties(phx.hostile PROPERTIES TIMEOUT 60)

# phx.extremes: analytic boxes at the numerical extremes (far from the origin, tiny, 1e6
# aspect ratios, slivers, the camera inside the grid or on a vertex, 1e-3 degree views,
# sub-pixel grids, opaque media, a million cells) by every render method, against the
# analytic optical depth; bounds and today's known limits in the script's tables. Writes
# every number to extremes.json in the build tree.
add_test(NAME phx.extremes COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_extremes.py
                                   $<TARGET_FILE:phx_cli> --json ${CMAKE_CURRENT_BINARY_DIR}/extremes.json)
set_tests_properties(phx.extremes PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# phx.regions: --region. gen:shell cut into 4 kd boxes, each rendered on its own and the
# images blended in the boxes' visibility order, against the whole render and the
# reference (emission, transfer function, absorption; hex and exact; parallel,
# perspective and inside the grid): the mechanism the MPI ranks' regions use.
add_test(NAME phx.regions COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_regions.py
                                  $<TARGET_FILE:phx_cli>)
set_tests_properties(phx.regions PROPERTIES TIMEOUT 600)
