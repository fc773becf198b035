# tests/gpu -- the device engine (core/engine/gpu/) against the CPU engine.
#   gpu_engine_host  the device algorithms on the host: bitwise the CPU
#                    engine's trajectories (every build; labels fast, gpu-host)
#   gpu_engine_cuda  the CUDA engine on a GPU (label gpu): skipped, with the
#                    reason, where no GPU is visible or the build has no CUDA
dust_add_test(test_gpu_engine test_gpu_engine.c LABELS "fast;gpu-host" TIMEOUT 300)
add_test(NAME gpu_engine_cuda COMMAND test_gpu_engine cuda)
set_tests_properties(gpu_engine_cuda PROPERTIES LABELS "gpu" TIMEOUT 600 SKIP_RETURN_CODE 77)
