// lensmap — default run-time options of the AddressSanitizer build (-DLENSMAP_SANITIZE=ON).
//
// The sanitizer runtime of GCC 12 (Debian 12; up to GCC 13 and LLVM 16) intercepts
// __tls_get_addr and takes a dynamic TLS block whose start lies 16 bytes into a page for one
// with glibc 2.19's header, reading a length from the two words before it. Since glibc 2.25
// there is no such header: once a module loaded with dlopen (lib/module: the OpenImageIO or
// Embree module) has dynamic TLS, a block that lands on that offset by chance gives
// LeakSanitizer's tracer a bogus range and it dies at exit ("Tracer caught signal 11"), after a
// run that succeeded (google/sanitizers#1322). Not intercepting __tls_get_addr keeps leak
// detection on; only pointers held in dynamic TLS alone would be reported as leaks. An
// ASAN_OPTIONS in the environment still overrides this.
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options() {  // NOLINT(bugprone-reserved-identifier)
  return "intercept_tls_get_addr=0";
}
#endif
