# RT machinery tests with a fake clock (issue 4).
svoc_add_test(test_runtime LABELS unit SOURCES test_runtime.cpp LIBS svoc_runtime)
