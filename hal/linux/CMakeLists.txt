# The Linux implementations of the portable hal/ interfaces other than CAN (hal::Clock on clock_gettime). Not built
# with AXIS_FIRMWARE_ONLY; the MCU's counterparts live under hal/stm32/.
add_library(axis_hal_linux STATIC src/monotonic_clock.cpp)
target_include_directories(axis_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_hal_linux PUBLIC axis_hal)
