# The Python package's tests (issue 8): the C side of the identity tests.
$(BUILD)/tests/bindings/c_calls: $(BUILD)/tests/bindings/c_calls.o $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $^ $(FEATURES_LIBS)
test-only: $(BUILD)/tests/bindings/c_calls
# localhdp.auth against the C envelope (runtime/auth).
$(BUILD)/tests/bindings/c_auth: $(BUILD)/tests/bindings/c_auth.o $(AUTH_LIB)
	$(CC) -o $@ $< $(AUTH_LIBS)
test-only: $(BUILD)/tests/bindings/c_auth
