# pss_renderer: off-screen OpenGL rendering of the world and the plain-data scene (OSMesa, EGL),
# PNG and JPEG encoding
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# every shader is validated, then all are embedded as string constants
set(pss_shader_dir ${PROJECT_SOURCE_DIR}/shaders)
set(pss_shaders ${pss_shader_dir}/lit.vert ${pss_shader_dir}/lit.frag
                ${pss_shader_dir}/flat.vert ${pss_shader_dir}/flat.frag)
set(pss_shader_stamps)
# the stamps' folder: Ninja makes an output's folder itself, the Makefile generators do not
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/shaders)
foreach(shader IN LISTS pss_shaders)
  get_filename_component(name ${shader} NAME)
  set(stamp ${CMAKE_CURRENT_BINARY_DIR}/shaders/${name}.valid)
  add_custom_command(
    OUTPUT ${stamp}
    COMMAND ${GLSLANG_VALIDATOR} ${shader}
    COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
    DEPENDS ${shader}
    COMMENT "Validating shader ${name}"
    VERBATIM)
  list(APPEND pss_shader_stamps ${stamp})
endforeach()
set(pss_shader_cpp ${CMAKE_CURRENT_BINARY_DIR}/shader_sources.cpp)
add_custom_command(
  OUTPUT ${pss_shader_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${pss_shader_cpp} "-DSHADERS=${pss_shaders}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${pss_shaders} ${pss_shader_stamps} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

add_library(pss_renderer
  src/camera.cpp
  src/contact_sheet.cpp
  src/egl_context.cpp
  src/gl_api.cpp
  src/gl_context.cpp
  src/image.cpp
  src/jpeg.cpp
  src/osmesa_context.cpp
  src/renderer.cpp
  src/scene_geometry.cpp
  ${pss_shader_cpp}
)
add_library(pss::renderer ALIAS pss_renderer)
target_include_directories(pss_renderer PUBLIC include PRIVATE src)
# GL is reached only through the backends' proc-address functions: link OSMesa and EGL, never
# libGL or libOpenGL
target_link_libraries(pss_renderer
  PUBLIC pss::predictor pss_options
  PRIVATE PkgConfig::OSMESA PkgConfig::EGL PNG::PNG PkgConfig::TURBOJPEG)
