# Evaluation tests (issue 7): folds, the teacher's rules and metrics on
# scripted learners, reading BoW / manifest / folder inputs (through
# hdp-dict and hdp-bow), both tools end to end.
EVAL_TEST := $(BUILD)/tests/eval/test_eval
$(BUILD)/tests/eval/test_eval.o: CFLAGS_ALL += $(EVAL_CFLAGS) -DTOOLS_DIR='"$(BUILD)"'
$(BUILD)/tests/eval/test_eval.o: | $(LCMTYPES_STAMP)
$(EVAL_TEST): $(BUILD)/tests/eval/test_eval.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) \
    | $(EVAL_OFFLINE) $(EVAL_OPEN) $(HDP_DICT) $(HDP_BOWTOOL)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

TEST_PROGS  += $(EVAL_TEST)
ALL_TARGETS += $(EVAL_TEST)
# The gensim peer's server: lazy builds answer as rebuilding at every teach.
TEST_PROGS  += tests/eval/test_gensim_learner.sh
