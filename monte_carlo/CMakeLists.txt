# Master-equation Monte Carlo: its own library on top of kernels/, no deal.II.
file(GLOB montecarlo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(granbath_montecarlo STATIC ${montecarlo_sources})
target_include_directories(granbath_montecarlo PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granbath_montecarlo
  PUBLIC granbath_kernels granbath_random123 Threads::Threads PkgConfig::FFTW3
         nlohmann_json::nlohmann_json
  PRIVATE granbath_warnings)
# -fno-math-errno: sqrt inlines without an errno branch (errno is never read).
# -ffp-contract=off: the lanes test and the reproducibility guarantees rely on
# bit-identical arithmetic between the vector lanes and the scalar reference;
# an FMA contraction (which GCC may emit wherever the target has FMA) would
# round differently in one of them.
target_compile_options(granbath_montecarlo PRIVATE -Wno-psabi -fno-math-errno -ffp-contract=off)
# The hot loop is the library's whole cost: optimise it even in builds that
# leave CMAKE_BUILD_TYPE empty. No -march: the CI machine may differ.
if(NOT CMAKE_BUILD_TYPE MATCHES "Debug")
  target_compile_options(granbath_montecarlo PRIVATE -O3)
endif()
# ARS (random.h) needs the AES-NI intrinsics: -maes lets the compiler emit them,
# and only the ARS block function uses them (GCC never emits AES instructions on
# its own); the engine calls it only after checking the CPU (cpu_has_aes_ni()),
# so the binary still runs on x86-64 machines without AES-NI (Philox then).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-maes GRANBATH_HAVE_MAES)
if(GRANBATH_HAVE_MAES)
  target_compile_options(granbath_montecarlo PUBLIC -maes)
endif()
set_target_properties(granbath_montecarlo PROPERTIES POSITION_INDEPENDENT_CODE ON)
