#pragma once
// Symbol visibility of umwelt's shared libraries (libumwelt and the components
// umwelt_onnx, _io, _maps, _voxnet, _sim). They are compiled with hidden
// visibility (-fvisibility=hidden -fvisibility-inlines-hidden): only what a
// public header marks UMWELT_API is the libraries' ABI, everything else stays
// inside them. On ELF, exporting and importing are the same attribute, so one
// macro serves every library.
#if defined(__GNUC__) || defined(__clang__)
#define UMWELT_API __attribute__((visibility("default")))
#else
#define UMWELT_API
#endif

// Internals that the tests call directly (tests/runtime: the kernel registry,
// the CPU GEMM). Declared only in private headers under runtime/src, so no
// installed header offers them; exported so the tests can link against the
// library they test rather than a second copy of it.
#define UMWELT_INTERNAL_API UMWELT_API
