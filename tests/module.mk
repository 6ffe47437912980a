# tests/: CMocka test programs, one binary per file, built under
# $(OBJ)/tests/<dir>/<name>:
#   tests/proto/test_*.c   link the generated LCM C code
#   tests/edge/test_*.c    link libvsnedge.a
#   tests/host/test_*.cc   link libvsnsim.a and libvsncal.a
#   tests/**/test_*.sh     shell tests (run with VSN_BIN and VSN_BUILD set)
# Extra link flags for one test: LDFLAGS_<name> (e.g. -Wl,--wrap=ioctl).
TEST_PROTO := $(patsubst tests/proto/%.c,$(OBJ)/tests/proto/%,$(wildcard tests/proto/test_*.c))
TEST_EDGE := $(patsubst tests/edge/%.c,$(OBJ)/tests/edge/%,$(wildcard tests/edge/test_*.c))
TEST_HOST := $(patsubst tests/host/%.cc,$(OBJ)/tests/host/%,$(wildcard tests/host/test_*.cc))

$(TEST_PROTO): $(OBJ)/tests/proto/%: $(OBJ)/tests/proto/%.c.o $(PROTO_LIB)
	$(CC) $(LDFLAGS) $^ $(LDFLAGS_$(notdir $@)) $(LCM_LIBS) $(CMOCKA_LIBS) -lm -o $@

$(TEST_EDGE): $(OBJ)/tests/edge/%: $(OBJ)/tests/edge/%.c.o $(EDGE_LIB) $(PROTO_LIB)
	$(CC) $(LDFLAGS) $(LDFLAGS_$(notdir $@)) $^ $(EDGE_LIBS) $(CMOCKA_LIBS) -o $@

$(TEST_HOST): $(OBJ)/tests/host/%: $(OBJ)/tests/host/%.cc.o $(SIM_LIB) $(HOST_LIB) $(PROTO_LIB)
	$(CXX) $(LDFLAGS) $(LDFLAGS_$(notdir $@)) $^ $(HOST_LIBS) $(CMOCKA_LIBS) -o $@

TESTS += $(TEST_PROTO) $(TEST_EDGE) $(TEST_HOST)
TEST_SCRIPTS += $(sort $(wildcard tests/*/test_*.sh))
-include $(wildcard tests/*/*.mk)

# test_publish compares the edge's status version with VSN_VERSION.
$(OBJ)/tests/edge/test_publish.c.o: $(VERSION_H)
