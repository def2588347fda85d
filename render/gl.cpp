#include "render/gl.hpp"

#include <cstdio>
#include <stdexcept>
#include <vector>

namespace graft::render {
namespace {

bool g_loaded = false;

GLuint compile(GLenum type, const char* source, const std::string& name) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
    glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteShader(shader);
    throw std::runtime_error("cannot compile " + std::string(type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                             " shader of " + name + ": " + log.data());
  }
  return shader;
}

}  // namespace

std::string with_defines(const char* source, const std::string& defines) {
  std::string s(source);
  const std::size_t eol = s.find('\n');
  s.insert(eol == std::string::npos ? s.size() : eol + 1, defines);
  return s;
}

GLuint link_program(const char* vertex_source, const char* fragment_source, const std::string& name) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex_source, name);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment_source, name);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
    glGetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteProgram(program);
    throw std::runtime_error("cannot link shader program " + name + ": " + log.data());
  }
  return program;
}

void check_gl(const char* where) {
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    throw std::runtime_error(std::string("OpenGL error 0x") + [&] {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(error));
      return std::string(buf);
    }() + " in " + where);
  }
}

bool gl_loaded() { return g_loaded; }

void load_gl(GLADloadfunc get_proc_address, const char* who) {
  const int version = gladLoadGL(get_proc_address);
  if (version == 0) throw std::runtime_error(std::string("cannot load OpenGL functions through ") + who);
  if (GLAD_VERSION_MAJOR(version) * 10 + GLAD_VERSION_MINOR(version) < 33) {
    throw std::runtime_error(std::string("OpenGL 3.3 core is required, ") + who + " offers " +
                             std::to_string(GLAD_VERSION_MAJOR(version)) + "." +
                             std::to_string(GLAD_VERSION_MINOR(version)));
  }
  g_loaded = true;
}

}  // namespace graft::render
