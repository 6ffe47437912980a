# tools/bench/bundle.mk: the global BA's back ends, bundle_lm against Ceres
# (SPARSE_SCHUR, DENSE_SCHUR, ITERATIVE_SCHUR + SCHUR_JACOBI) on the same
# problems; `make bench` runs it, JSON in build/bench/bundle.json.
BUNDLE_BENCH := $(OBJ)/tools/bench/bundle_bench
$(BUNDLE_BENCH): $(OBJ)/tools/bench/bundle_bench.cc.o $(SIM_LIB) $(HOST_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) $^ $(HOST_LIBS) -o $@
BENCHES += $(BUNDLE_BENCH)
