holefill_module(extract SOURCES extract.cpp
  DEPS holefill::core holefill::volume holefill::mesh)
