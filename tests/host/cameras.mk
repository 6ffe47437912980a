# tests/host/cameras.mk: a helper of tests/host/test_cameras_live.sh that
# publishes hostile configs to an edge (built with the host tests; not a test itself).
CAMERAS_TEST_TOOLS := $(OBJ)/tests/host/vsn_config_sender
$(OBJ)/tests/host/vsn_config_sender: $(OBJ)/tests/host/vsn_config_sender.cc.o $(PROTO_LIB)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -o $@
$(TEST_HOST): | $(CAMERAS_TEST_TOOLS)
