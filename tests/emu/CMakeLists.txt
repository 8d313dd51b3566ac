# The emulator image in QEMU against its host twin (emu-cases-host), float and fixed point: tools/emu_cases/compare.sh.
# The images are built by their own cross presets (tools/test builds them first); without them, or without
# qemu-system-arm, the test is skipped (exit 77).
add_test(NAME emu_matches_host
         COMMAND ${PROJECT_SOURCE_DIR}/tools/emu_cases/compare.sh --host $<TARGET_FILE:emu-cases-host>
                 --shift ${AXIS_EMU_ICOUNT_SHIFT}
                 --image float=${PROJECT_SOURCE_DIR}/build/stm32f405-emu/tools/axis_image/axis-emu.elf
                 --image fixed=${PROJECT_SOURCE_DIR}/build/stm32f405-emu-fixed/tools/axis_image/axis-emu.elf)
set_tests_properties(emu_matches_host PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS emu)

# The CAN path (node, CiA 402 master and simulated drive in one image) against its host twin, float.
add_test(NAME can_emu_matches_host
         COMMAND ${PROJECT_SOURCE_DIR}/tools/emu_cases/compare.sh --host $<TARGET_FILE:can-loop-host>
                 --shift ${AXIS_EMU_ICOUNT_SHIFT}
                 --image float=${PROJECT_SOURCE_DIR}/build/stm32f405-emu/tools/axis_image/axis-can-emu.elf)
set_tests_properties(can_emu_matches_host PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS emu)

# The fault record survives the reset its handler triggers (an undefined instruction, then the second boot reads it).
add_test(NAME fault_record_survives_reset
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_image.sh
                 ${PROJECT_SOURCE_DIR}/build/stm32f405-emu/tools/axis_image/axis-fault-emu.elf ${AXIS_EMU_ICOUNT_SHIFT})
set_tests_properties(fault_record_survives_reset PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS emu)
