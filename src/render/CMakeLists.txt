holefill_module(render SOURCES image.cpp font.cpp render_mesh.cpp
  DEPS holefill::core PRIVATE PNG::PNG)
