# cmake -DIN=shader.glsl -DOUT=header.h -DSYMBOL=name -P embed_shader.cmake
# Writes OUT declaring `inline constexpr char SYMBOL[]` holding IN's text verbatim as a raw string.
file(READ "${IN}" source)
string(FIND "${source}" ")eddy_glsl\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter )eddy_glsl\"")
endif()
file(WRITE "${OUT}.tmp"
     "// Generated from ${IN} by render/embed_shader.cmake; edit the shader, not this file.\n"
     "#pragma once\n"
     "namespace eddy::shaders {\n"
     "inline constexpr char ${SYMBOL}[] = R\"eddy_glsl(${source})eddy_glsl\";\n"
     "}  // namespace eddy::shaders\n")
# Only touch OUT when the text changed, so unchanged shaders do not rebuild the renderer.
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
