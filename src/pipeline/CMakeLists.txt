holefill_module(pipeline SOURCES pipeline.cpp
  DEPS holefill::scan holefill::align holefill::merge holefill::ops holefill::fill holefill::handles holefill::extract holefill::mesh holefill::eval)
