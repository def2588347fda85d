#pragma once
// The one way render/ reaches OpenGL: glad's 3.3 core loader (loaded by OffscreenContext or by
// the window), plus small helpers for shaders and error checks.
#include <glad/gl.h>

#include <string>

namespace graft::render {

// Compiles and links a program from vertex + fragment sources; throws std::runtime_error with
// the driver's log and `name` on failure.
GLuint link_program(const char* vertex_source, const char* fragment_source, const std::string& name);

// `source` with `defines` (lines of #define) inserted after its first line, the #version line.
std::string with_defines(const char* source, const std::string& defines);

// Throws std::runtime_error naming `where` if glGetError reports an error.
void check_gl(const char* where);

// True once gladLoadGL succeeded in this process (a context is or was current).
bool gl_loaded();

// Loads glad through the given proc-address function for the current context and checks that
// it offers OpenGL 3.3 core or better. Throws std::runtime_error otherwise.
void load_gl(GLADloadfunc get_proc_address, const char* who);

}  // namespace graft::render
