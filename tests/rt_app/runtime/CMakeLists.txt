# RT machinery tests with a fake clock.
svoc_add_test(test_runtime LABELS unit SOURCES test_runtime.cpp LIBS svoc_runtime)
