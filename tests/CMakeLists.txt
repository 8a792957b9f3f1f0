# Tests. Run them all with: ctest --test-dir build --output-on-failure

# Scripts run under Debian's interpreter, which has numpy, matplotlib and
# scipy (Student's t of Table 2); the
# first python3 on PATH may be another one (a pyenv build without numpy, say).
set(ROCKSHED_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 with numpy, matplotlib, scipy and pytest")
execute_process(COMMAND ${ROCKSHED_PYTHON} -c "import numpy, matplotlib, scipy.stats, pytest"
  RESULT_VARIABLE _py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _py_ok EQUAL 0)
  message(FATAL_ERROR "${ROCKSHED_PYTHON} cannot import numpy, matplotlib, scipy and pytest: install "
    "python3-numpy python3-matplotlib python3-scipy python3-pytest (see README.md)")
endif()

# Unit tests of the arithmetic of the styles (GoogleTest, milliseconds).
find_package(GTest REQUIRED)
add_executable(test_kernels unit/test_damping_kernel.cpp unit/test_energy_budget_kernel.cpp
  unit/test_progress_line.cpp unit/test_rolling_work_kernel.cpp unit/test_slip_work_kernel.cpp)
target_link_libraries(test_kernels PRIVATE rockshed_styles GTest::gtest_main)
target_compile_options(test_kernels PRIVATE -Wall -Wextra)
include(GoogleTest)
gtest_discover_tests(test_kernels TEST_PREFIX "unit." PROPERTIES LABELS unit)

# The same styles without the AVX2 variants of the damping kernels, for the
# bit-for-bit check damping.clones (the scalar variant never runs otherwise
# on an AVX2 processor).
get_target_property(_styles_src rockshed_styles SOURCES)
list(TRANSFORM _styles_src PREPEND ${PROJECT_SOURCE_DIR}/)
add_executable(liggghts-pfc-noclones ${PROJECT_SOURCE_DIR}/plugin/main.cpp ${_styles_src})
target_compile_definitions(liggghts-pfc-noclones PRIVATE DAMPING_LOCAL_NO_TARGET_CLONES)
target_include_directories(liggghts-pfc-noclones SYSTEM PRIVATE ${LIGGGHTS_INCLUDE_DIR})
target_include_directories(liggghts-pfc-noclones PRIVATE ${PROJECT_SOURCE_DIR}/plugin)
target_include_directories(liggghts-pfc-noclones SYSTEM AFTER PRIVATE ${ROCKSHED_STUB_DIR})
target_link_libraries(liggghts-pfc-noclones PRIVATE ${LIGGGHTS_LIBRARY} MPI::MPI_CXX)

# fix wall/gran/lean with one term of its kernel computed another way: the
# negative control of tests/scene/test_wall_gran_lean.py, which must see it.
add_executable(liggghts-pfc-wallmutant ${PROJECT_SOURCE_DIR}/plugin/main.cpp ${_styles_src})
target_compile_definitions(liggghts-pfc-wallmutant PRIVATE FIX_WALL_GRAN_LEAN_MUTANT)
target_include_directories(liggghts-pfc-wallmutant SYSTEM PRIVATE ${LIGGGHTS_INCLUDE_DIR})
target_include_directories(liggghts-pfc-wallmutant PRIVATE ${PROJECT_SOURCE_DIR}/plugin)
target_include_directories(liggghts-pfc-wallmutant SYSTEM AFTER PRIVATE ${ROCKSHED_STUB_DIR})
target_link_libraries(liggghts-pfc-wallmutant PRIVATE ${LIGGGHTS_LIBRARY} MPI::MPI_CXX)

# fix damping/local against exact results, one LIGGGHTS check per test.
foreach(check free_fall oscillator rotation order restart mpi stock bad_input reference extremes
    edits chunks deletion deleted lost refusals clones)
  add_test(NAME damping.${check}
    COMMAND ${ROCKSHED_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/damping/damping_checks.py ${check}
      --exe $<TARGET_FILE:liggghts-pfc>
      --scalar-exe $<TARGET_FILE:liggghts-pfc-noclones>
      --stock ${LIGGGHTS_STOCK_EXECUTABLE}
      --mpiexec ${MPIEXEC_EXECUTABLE}
      --workdir ${CMAKE_CURRENT_BINARY_DIR}/damping/${check})
  set_tests_properties(damping.${check} PROPERTIES LABELS damping TIMEOUT 600)
endforeach()

# fix slip/work against exact results (a sliding sphere, a sliding pair on
# 1 and 2 ranks, a frictional pile's budget, refusals, pair gran/lean's
# tally against the contact pass), seconds each.
foreach(check slide pair pile edits refusals tally)
  add_test(NAME slip.${check}
    COMMAND ${ROCKSHED_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/slip/slip_checks.py ${check}
      --exe $<TARGET_FILE:liggghts-pfc>
      --mpiexec ${MPIEXEC_EXECUTABLE}
      --workdir ${CMAKE_CURRENT_BINARY_DIR}/slip/${check})
  set_tests_properties(slip.${check} PROPERTIES LABELS slip TIMEOUT 600)
endforeach()

# The restart and MPI harness of the stateful styles (restart/restart_harness.py):
# N steps, a restart file (between runs, and during a run with `restart N`),
# N more, against 2N straight, on 1 and 2 ranks, written on 1 and read on 2.
#   ctest --test-dir build -L restart --output-on-failure
foreach(case damping_local damping_local_friction rolling_work energy_budget slip_work wall_gran_lean)
  add_test(NAME restart.${case}
    COMMAND ${ROCKSHED_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/restart/restart_harness.py ${case}
      --exe $<TARGET_FILE:liggghts-pfc>
      --mpiexec ${MPIEXEC_EXECUTABLE}
      --workdir ${CMAKE_CURRENT_BINARY_DIR}/restart/${case})
  set_tests_properties(restart.${case} PROPERTIES LABELS restart TIMEOUT 600)
endforeach()

# One pytest run as one CTest test, with the driver under test in
# LIGGGHTS_PFC (the tests that run LIGGGHTS read it; the others ignore it).
# A run in which a test skipped exits with 77 (support/skips_show.py), which
# CTest reports as skipped: a skip never reads as passed.
function(add_pytest name)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -E env LIGGGHTS_PFC=$<TARGET_FILE:liggghts-pfc>
      ROCKSHED_WALL_MUTANT=$<TARGET_FILE:liggghts-pfc-wallmutant>
      PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/support
      ${ROCKSHED_PYTHON} -m pytest -q -p no:cacheprovider -p skips_show ${ARGN}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endfunction()

# Post-processing (pytest on synthetic run folders, seconds).
add_pytest(post.pytest ${PROJECT_SOURCE_DIR}/tests/python)
set_tests_properties(post.pytest PROPERTIES LABELS post TIMEOUT 600)

# The drivers (scripts/rockshed/drivers/) on a stand-in for LIGGGHTS: the
# bed lock, the check of a cached bed, the stop of a process tree, FAILED
# and its stage (seconds).
add_pytest(drivers.pytest ${PROJECT_SOURCE_DIR}/tests/drivers)
set_tests_properties(drivers.pytest PROPERTIES LABELS drivers TIMEOUT 600)

# Sweeps: the machinery with a stand-in for run_case.sh (seconds), and a tiny
# real sweep on the tiny bed (half a minute).
add_pytest(sweep.machinery ${PROJECT_SOURCE_DIR}/tests/sweep/test_sweep_machinery.py)
add_pytest(sweep.tiny ${PROJECT_SOURCE_DIR}/tests/sweep/test_sweep_real.py)
set_tests_properties(sweep.machinery sweep.tiny PROPERTIES LABELS sweep TIMEOUT 1200)

# Sweeps on a one-node Slurm cluster that the test starts and stops (the
# Slurm route of docs/sweeps.md against sweep.sh), and MPI ranks from a Slurm
# allocation and from an Open MPI hostfile (tiny bed; needs slurm-wlm, munge
# and root; a minute of 2 cores).
add_pytest(cluster.slurm ${PROJECT_SOURCE_DIR}/tests/cluster)
set_tests_properties(cluster.slurm PROPERTIES LABELS cluster TIMEOUT 1200 COST 150)

# Scene decks and run_case.sh on a tiny bed (LIGGGHTS runs, about a minute).
# The extremes (test_extremes.py, two minutes) run as their own test, so
# that ctest -j2 runs them beside the rest of the scene tests.
add_pytest(scene.pytest ${PROJECT_SOURCE_DIR}/tests/scene
  --ignore=${PROJECT_SOURCE_DIR}/tests/scene/test_extremes.py
  --ignore=${PROJECT_SOURCE_DIR}/tests/scene/test_reference.py
  --ignore=${PROJECT_SOURCE_DIR}/tests/scene/test_platetest.py
  --ignore=${PROJECT_SOURCE_DIR}/tests/scene/test_calibration_preparation.py
  --ignore=${PROJECT_SOURCE_DIR}/tests/scene/test_reference_run.py)
add_pytest(scene.extremes ${PROJECT_SOURCE_DIR}/tests/scene/test_extremes.py)
# The plate-load test (run_platetest.sh) on one sphere and on the tiny bed
# (about 40 s), beside the others under ctest -j2.
add_pytest(scene.platetest ${PROJECT_SOURCE_DIR}/tests/scene/test_platetest.py)
# The calibration specimen prepared like the bed (compact_mu, cal_phi_target;
# about 20 runs of the 98-sphere specimen and a tiny compacted bed,
# a minute and a half of one core).
add_pytest(scene.calibration_preparation ${PROJECT_SOURCE_DIR}/tests/scene/test_calibration_preparation.py)
set_tests_properties(scene.pytest scene.extremes scene.platetest scene.calibration_preparation
  PROPERTIES LABELS scene TIMEOUT 1200)
# The full reference case on 2 ranks (several minutes): skipped, and shown
# as skipped, unless ROCKSHED_LONG=1 is in the environment:
#   ROCKSHED_LONG=1 ctest --test-dir build -L long --output-on-failure
add_pytest(scene.reference ${PROJECT_SOURCE_DIR}/tests/scene/test_reference.py)
# runs/reference (README.md's first command, run by .ci/run before the
# tests) against results-ref/h10-reference; skipped, and shown, without it.
add_pytest(scene.reference_run ${PROJECT_SOURCE_DIR}/tests/scene/test_reference_run.py)
set_tests_properties(scene.reference_run PROPERTIES LABELS scene TIMEOUT 300)
set_tests_properties(scene.reference PROPERTIES LABELS "scene;long" TIMEOUT 3600)
# The long tests first, so that ctest -j2 on a fresh build (no timing data
# yet) does not leave one of them running alone at the end.
set_tests_properties(scene.extremes PROPERTIES COST 300)
set_tests_properties(scene.pytest PROPERTIES COST 200)
set_tests_properties(sweep.tiny PROPERTIES COST 100)
set_tests_properties(scene.calibration_preparation PROPERTIES COST 80)
