holefill_module(slice SOURCES slice.cpp
  DEPS holefill::core holefill::volume holefill::render)
