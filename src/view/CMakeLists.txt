holefill_module(view SOURCES view.cpp
  DEPS holefill::core holefill::volume holefill::ops holefill::slice holefill::render holefill::mesh
       holefill::extract holefill::fill holefill::handles holefill::pipeline)
