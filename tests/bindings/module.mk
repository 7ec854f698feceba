# The Python package's tests (issue 8): the C side of the identity tests.
$(BUILD)/tests/bindings/c_calls: $(BUILD)/tests/bindings/c_calls.o $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $^ $(FEATURES_LIBS)
test-only: $(BUILD)/tests/bindings/c_calls
