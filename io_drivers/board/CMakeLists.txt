# The board's portable core (gate logic, watchdog, trips, heartbeat; the split's inner loop, QSGs).
add_subdirectory(core)

# The board protocol (docs/BOARD_PROTOCOL.md): pure codecs shared by the front ends and the board
# emulator, and the bus budget.
add_library(svoc_board_codec STATIC can_codec.cpp serial_codec.cpp bus_budget.cpp)
target_include_directories(svoc_board_codec INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil>)
target_compile_features(svoc_board_codec PUBLIC cxx_std_20)
svoc_target_options(svoc_board_codec)

# svoc_bus_budget: prints / checks the bus budget of a link configuration.
add_executable(svoc_bus_budget bus_budget_main.cpp)
target_link_libraries(svoc_bus_budget PRIVATE svoc_board_codec CLI11::CLI11)
svoc_target_options(svoc_bus_budget)

# The two sides of the link's session, sans-IO (time comes in, frames go out): the controller's
# (HostSession, used by the SocketCAN and serial front ends) and the board's (BoardSession with the
# board's safety logic BoardLogic, used by the board emulator over either transport).
add_library(svoc_board_session STATIC host_session.cpp board_session.cpp board_logic.cpp)
target_link_libraries(svoc_board_session PUBLIC svoc_board_codec svoc_board_core)
svoc_target_options(svoc_board_session)

# The split control's link (split_budget.hpp): the exchange rate and delay from the bus budget, the
# link specification, the wire's quantisation of the split messages.
add_library(svoc_board_split STATIC split_budget.cpp)
target_link_libraries(svoc_board_split PUBLIC svoc_board_codec svoc_board_core)
svoc_target_options(svoc_board_split)
