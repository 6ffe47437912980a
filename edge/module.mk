# edge/: the camera-board program vsn-edge (C11, libc + V4L2 + liblcm).
# Every edge/*.c but main.c goes into libvsnedge.a, which the tests link.
EDGE_SRCS := $(filter-out edge/main.c,$(wildcard edge/*.c))
EDGE_LIB := $(OBJ)/libvsnedge.a
EDGE_LIBS := $(LCM_LIBS) -lm
VSN_EDGE := $(BIN)/vsn-edge

$(EDGE_LIB): $(call objs_of,$(EDGE_SRCS))
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

ifneq ($(wildcard edge/main.c),)
$(VSN_EDGE): $(OBJ)/edge/main.c.o $(EDGE_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ $(EDGE_LIBS) -o $@
BINARIES += $(VSN_EDGE)
endif

edge: $(if $(wildcard edge/main.c),$(VSN_EDGE),$(EDGE_LIB))
LINT_C += $(wildcard edge/*.c edge/*.h)

# `make install` also installs the systemd unit (tools/vsn-edge.service);
# `make install-edge-unit` does only that.
SYSTEMD_UNIT_DIR ?= $(PREFIX)/lib/systemd/system
EDGE_UNIT_INSTALL = install -d $(DESTDIR)$(SYSTEMD_UNIT_DIR); \
  sed -e 's|@BINDIR@|$(PREFIX)/bin|g' tools/vsn-edge.service \
    > $(DESTDIR)$(SYSTEMD_UNIT_DIR)/vsn-edge.service; \
  chmod 0644 $(DESTDIR)$(SYSTEMD_UNIT_DIR)/vsn-edge.service;
INSTALL_EXTRA += $(EDGE_UNIT_INSTALL)
.PHONY: install-edge-unit
install-edge-unit:
	$(EDGE_UNIT_INSTALL)

# The version string (Makefile: VERSION_H); only version.c includes it.
$(OBJ)/edge/version.c.o: $(VERSION_H)
