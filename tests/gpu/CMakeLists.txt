# tests/gpu -- the device engine (core/engine/gpu/) against the CPU engine.
#   core_engine_gpu       the device algorithms on the host: bitwise the CPU
#                         engine's trajectories (every build; labels fast, gpu-host, unit)
#   core_engine_gpu_cuda  the CUDA engine on a GPU (label gpu): skipped, with the
#                    reason, where no GPU is visible or the build has no CUDA
dust_add_test(core_engine_gpu test_gpu_engine.c LABELS "fast;gpu-host;unit" TIMEOUT 300)
add_test(NAME core_engine_gpu_cuda COMMAND core_engine_gpu cuda)
set_tests_properties(core_engine_gpu_cuda PROPERTIES LABELS "gpu" TIMEOUT 600 SKIP_RETURN_CODE 77)
