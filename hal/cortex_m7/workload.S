/* The golden workload's bytes (recorded on the host by cfk-record-workload), linked into flash. */
  .section .workload, "a"
  .balign 8
  .global cfk_workload_begin
  .global cfk_workload_end
cfk_workload_begin:
  .incbin CFK_WORKLOAD_FILE
cfk_workload_end:
