if(TARGET holefill_bricks)
  holefill_test(bricks_test SOURCES bricks_test.cpp DEPS holefill::bricks holefill::shapes holefill::scan)
endif()
