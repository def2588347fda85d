// Sanitized builds: Mesa (OSMesa) keeps a few hundred bytes per process for the framebuffer of
// OSMesaMakeCurrent even after the context is unbound and destroyed; not ours to fix. This hook
// is read by LeakSanitizer's runtime; in other builds it is an unused function.
// (The graft executable has its own copy in app/gui/window.cpp.)
// NOLINTNEXTLINE(bugprone-reserved-identifier): the name is the runtime's, not ours to choose.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
