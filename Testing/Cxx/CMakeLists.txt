# VTK C++ tests of the module: each renders in a VTK window (the whole CTest run is under
# xvfb-run, see the Makefile), compares GetFloatImage() numerically against the CPU
# reference ray caster (the phx tool, run as a separate process on the same data and
# camera) and checks the on-screen look against a PNG baseline in Testing/Data/Baseline
# (vtkRegressionTestImage; -V baseline, -T output folder). Return code 125 skips.
#
# A plain CTest driver (create_test_sourcelist) rather than vtk_add_test_cxx: the latter
# needs VTK's ExternalData set-up for baselines. Floating-point exceptions stay disabled
# (llvmpipe raises SIGFPE otherwise), as DISABLE_FLOATING_POINT_EXCEPTIONS would.
set(phx_cxx_tests
  TestCombustorTransferFunction.cxx
  TestShellAbsorption.cxx
  TestMultiBlockCGNS.cxx
  TestOpaqueGeometry.cxx
  TestStateAfterVolume.cxx
  TestBadInput.cxx
  TestHostileValues.cxx
  TestEXRImageWriter.cxx
  TestReadmeExample.cxx
  TestFrameReuse.cxx
  TestLevelOfDetail.cxx)
set(phx_cxx_present)
foreach(t IN LISTS phx_cxx_tests)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t})
    list(APPEND phx_cxx_present ${t})
  endif()
endforeach()
create_test_sourcelist(phx_cxx_sources phxCxxTests.cxx ${phx_cxx_present})
add_executable(phxCxxTests ${phx_cxx_sources})
target_link_libraries(phxCxxTests PRIVATE ProjectedHexahedra::RenderingProjectedHexahedra
  phx phx_image
  VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore VTK::RenderingOpenGL2
  VTK::RenderingVolume VTK::IOXML VTK::IOParallel VTK::IOCGNSReader VTK::IOImage
  VTK::FiltersSources VTK::FiltersCore VTK::TestingRendering VTK::InteractionStyle
  OpenEXR::OpenEXRCore)
# The .vts reader with expat's reparse deferral off (tools/phx_xml_reader.h).
target_link_libraries(phxCxxTests PRIVATE phx_vtkxml)
vtk_module_autoinit(TARGETS phxCxxTests MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle
  VTK::RenderingVolumeOpenGL2)
target_include_directories(phxCxxTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

set(phx_cxx_temp ${CMAKE_CURRENT_BINARY_DIR}/Temporary)
file(MAKE_DIRECTORY ${phx_cxx_temp})
foreach(t IN LISTS phx_cxx_present)
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cxx.${name}
    COMMAND phxCxxTests ${name} -D ${PHX_DATA_DIR} -T ${phx_cxx_temp}
            -V ${PROJECT_SOURCE_DIR}/Testing/Data/Baseline/${name}.png)
  set_tests_properties(cxx.${name} PROPERTIES
    SKIP_RETURN_CODE 125 TIMEOUT 600
    FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
    ENVIRONMENT "PHX_TOOL=$<TARGET_FILE:phx_cli>;PHX_DATA_DIR=${PHX_DATA_DIR};PHX_TEMP=${phx_cxx_temp}")
endforeach()

# The README's C++ example is TestReadmeExample.cxx, verbatim.
add_test(NAME readme.examples
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
          -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/TestReadmeExample.cxx
          -P ${PROJECT_SOURCE_DIR}/cmake/phx_readme_check.cmake)

# The mapper never reads outside its input: TestBadInput (short points, cell arrays and
# point scalars among its cases) under valgrind, whose exit code fails the test on any
# invalid read. valgrind.supp holds what is not ours (ld.so, VTK 9.1). Skipped, loudly, without
# valgrind.
find_program(PHX_VALGRIND valgrind)
if(PHX_VALGRIND)
  add_test(NAME cxx.TestBadInput.valgrind
    COMMAND ${PHX_VALGRIND} --error-exitcode=1 --quiet
            --suppressions=${CMAKE_CURRENT_SOURCE_DIR}/valgrind.supp
            $<TARGET_FILE:phxCxxTests> TestBadInput -T ${phx_cxx_temp})
else()
  add_test(NAME cxx.TestBadInput.valgrind
    COMMAND ${CMAKE_COMMAND} -E echo "SKIP: valgrind is not installed (apt-get install valgrind)")
  set_tests_properties(cxx.TestBadInput.valgrind PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP:")
endif()
# Mesa's shader cache off: with an empty cache (a fresh machine) Mesa serialises each new
# program with uninitialised padding and compresses it on its disk-cache thread, which
# valgrind reports inside swrast_dri and libzstd (not the mapper's reads); with a warm
# cache the same run is clean.
set_tests_properties(cxx.TestBadInput.valgrind PROPERTIES
  SKIP_RETURN_CODE 125 TIMEOUT 600
  ENVIRONMENT "MESA_SHADER_CACHE_DISABLE=true"
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:")
