# svoc-console (scripts/console/, docs/CONSOLE.md): Python, no build step. The interpreter is the
# project's venv (scripts/pyvenv.sh: PyPI lcm, aiohttp, selenium); the page's uPlot comes from
# scripts/console_assets.sh (npm registry) into build/console_web. Both are made by scripts/test.sh.
set(_console_env PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts/console:${CMAKE_CURRENT_SOURCE_DIR}
                 SVOC_BUILD=${PROJECT_BINARY_DIR})

# The pure parts: telemetry view and grid estimator, command -> svoc-fault argv, tokens, past runs,
# the ops-bus URL and datagram parse, the load test's CPU accounting of process trees.
foreach(suite GridEstimatorTest ConsoleViewTest CommandsTest AccessTest RunsTest UdpmParseTest ProcStatTest)
  add_test(NAME ConsoleUnit.${suite}
           COMMAND ${CMAKE_COMMAND} -E env ${_console_env} ${SVOC_VENV_PYTHON} -m unittest -v test_console_unit.${suite})
  set_tests_properties(ConsoleUnit.${suite} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()
# The console's trip-cause names: svoc-sim's (--list-names, rt_app/common/names.hpp); a table that diverges
# from the console's units is refused.
add_test(NAME ConsoleUnit.TheTripCauseNamesAreSvocSimsAndADivergingTableIsRefused
         COMMAND ${CMAKE_COMMAND} -E env ${_console_env} ${SVOC_VENV_PYTHON} -m unittest -v test_console_unit.NamesTest)
set_tests_properties(ConsoleUnit.TheTripCauseNamesAreSvocSimsAndADivergingTableIsRefused PROPERTIES LABELS unit TIMEOUT 60)
# The console's names of the status / ack codes against the consts of lcm_types/*.lcm (lcm-gen --python).
add_test(NAME ConsoleUnit.EveryStatusAndAckCodeOfTheLcmDefinitionsHasAConsoleName
         COMMAND ${CMAKE_COMMAND} -E env ${_console_env} ${SVOC_VENV_PYTHON} -m unittest -v test_console_unit.LcmCodesTest)
set_tests_properties(ConsoleUnit.EveryStatusAndAckCodeOfTheLcmDefinitionsHasAConsoleName PROPERTIES LABELS unit TIMEOUT 60)

# The console's own ops-bus receive path: its kernel filter on real udpm (netns), against PyPI lcm.
add_test(NAME ConsoleUdpm.TheKernelFilterDropsFragmentsAndJunkAndLcmsMessagesArriveIntact
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_COMMAND} -E env
                 ${_console_env} ${SVOC_VENV_PYTHON} -m unittest -v test_console_udpm)
set_tests_properties(ConsoleUdpm.TheKernelFilterDropsFragmentsAndJunkAndLcmsMessagesArriveIntact
                     PROPERTIES LABELS integration TIMEOUT 60)
