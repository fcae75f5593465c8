# The serial front end over a pty pair (label unit).

svoc_add_test(test_serial_frontend LABELS unit
  SOURCES test_serial_frontend.cpp
  LIBS svoc_io_serial svoc_malloc_guard)
