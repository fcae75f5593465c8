# svoc-console (scripts/console/, docs/CONSOLE.md) against a running HIL: the page in a browser, lcm-spy.
set(_console_env PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts/console:${CMAKE_CURRENT_SOURCE_DIR}
                 SVOC_BUILD=${PROJECT_BINARY_DIR})

# Debian's headless chromium drives the page against a lock-step HIL (svoc-plant + svoc-rt over LCM
# udpm), each test in its own private network namespace. Screenshots: build/tests/system/console/artifacts/.
# Serial: a browser, the HIL and the console share the machine's 2 cores.
foreach(case LiveValuesMatchTheTelemetryWithinOneUpdate
             AFaultInjectedFromThePageReachesThePlantAndShowsInThePlots
             CommandsWithoutTheTokenOrWithABadValueAreRefusedVisibly
             ThePageKeepsWorkingWhenSvocRtRestarts
             TheScrolledPlotsShowWhatAWholeRedrawOfTheSameDataShows)
  add_test(NAME Console.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_COMMAND} -E env ${_console_env}
                   ${SVOC_VENV_PYTHON} -m unittest -v test_console_browser.Console.test_${case})
  set_tests_properties(Console.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
# A real target (a fake SCPI source on 127.0.0.1 in the namespace, no HIL): the dry run first, --arm
# only after the operator confirms.
add_test(NAME Console.ARealTargetGetsNothingUntilTheOperatorConfirmsTheDryRun
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_COMMAND} -E env ${_console_env} ${SVOC_VENV_PYTHON}
                 -m unittest -v test_console_browser.ConsoleRealTarget.test_ARealTargetGetsNothingUntilTheOperatorConfirmsTheDryRun)
set_tests_properties(Console.ARealTargetGetsNothingUntilTheOperatorConfirmsTheDryRun PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)

# lcm-spy with the project's Java types under Xvfb (needs svoc_lcm_types.jar: a JDK and liblcm-java).
if(TARGET svoc_lcm_types_java)
  add_test(NAME LcmSpy.ShowsTheOpsBusWithTheProjectTypesUnderXvfb
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/lcm_spy_test.sh
                   ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(LcmSpy.ShowsTheOpsBusWithTheProjectTypesUnderXvfb PROPERTIES LABELS integration TIMEOUT 120 RUN_SERIAL TRUE)
endif()
