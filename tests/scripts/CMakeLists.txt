# Tests of scripts/ (Python, no build step).
add_subdirectory(console)

# scripts/gridcode_report.py's loader of config/gridcodes/*.toml: unknown tables and keys refused, naming
# them and the allowed ones, as the C++ loaders do. Debian's python3 (the script needs its matplotlib).
foreach(case EveryShippedGridCodeLoads AnUnknownTableIsRefusedNamingItAndTheAllowedOnes
             AnUnknownKeyIsRefusedNamingItAndTheAllowedOnes AMissingTableOrAWrongShapeIsRefused
             TheReportRefusesABadGridCodeFileWithExit2AndWritesNothing)
  add_test(NAME GridCodeReport.${case}
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts:${CMAKE_CURRENT_SOURCE_DIR}
                   /usr/bin/python3 -m unittest -v test_gridcode_report.GridCodeFile.test_${case})
  set_tests_properties(GridCodeReport.${case} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()
