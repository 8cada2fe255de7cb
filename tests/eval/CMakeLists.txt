holefill_test(eval_test SOURCES eval_test.cpp DEPS holefill::eval)
