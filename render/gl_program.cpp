#include "render/gl_program.h"

#include <glad/gl.h>

#include <algorithm>
#include <stdexcept>

namespace eddy {
namespace {

GLuint compile(GLenum stage, const std::string& source, const std::string& name) {
  const GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    throw std::runtime_error("shader " + name + (stage == GL_VERTEX_SHADER ? " (vertex)" : " (fragment)") +
                             " failed to compile:\n" + log);
  }
  return shader;
}

}  // namespace

unsigned buildProgram(const std::string& vertexSource, const std::string& fragmentSource,
                      const std::string& name) {
  const GLuint vertex = compile(GL_VERTEX_SHADER, vertexSource, name);
  GLuint fragment = 0;
  try {
    fragment = compile(GL_FRAGMENT_SHADER, fragmentSource, name);
  } catch (...) {
    glDeleteShader(vertex);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  glDetachShader(program, vertex);
  glDetachShader(program, fragment);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    throw std::runtime_error("shader program " + name + " failed to link:\n" + log);
  }
  return program;
}

std::string afterVersionLine(const std::string& source, const std::string& insert) {
  const std::size_t afterVersion = source.find('\n') + 1;
  return source.substr(0, afterVersion) + insert + source.substr(afterVersion);
}

void uploadR32F3D(unsigned texture, const GridShape& shape, const float* data, GridShape& allocated) {
  glBindTexture(GL_TEXTURE_3D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (shape == allocated) {
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, shape.nx, shape.ny, shape.nz, GL_RED, GL_FLOAT, data);
  } else {
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, shape.nx, shape.ny, shape.nz, 0, GL_RED, GL_FLOAT, data);
    allocated = shape;
  }
}

}  // namespace eddy
