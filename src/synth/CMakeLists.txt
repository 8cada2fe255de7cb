holefill_module(synth SOURCES synth.cpp
  DEPS holefill::core holefill::volume holefill::shapes TBB::tbb)
