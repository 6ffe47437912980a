# tools/bench/body.mk: latency of `vsncal track --bodies` (last camera's
# message -> published vsn.rigid_body_t) for 8 cameras x 4 bodies of 5
# markers, beside the markers-only figure; JSON in build/bench/bodies.json.
BODY_BENCH := $(OBJ)/tools/bench/body_bench
$(BODY_BENCH): $(OBJ)/tools/bench/body_bench.cc.o $(SIM_LIB) $(HOST_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) $^ $(HOST_LIBS) -o $@
BENCHES += $(BODY_BENCH)
