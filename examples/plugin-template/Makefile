# Builds the template plugin with pkg-config only, no CMake:
#   make PKG_CONFIG_PATH=/prefix/lib/pkgconfig [OUT=dir]   -> OUT/template_spring.so
#   make install                                          -> granite's plugin folder
PKG_CONFIG ?= pkg-config
OUT ?= .
CFLAGS ?= -O2 -g
# GNU make before 4.4 (Debian 12 has 4.3) does not export a command-line or exported
# variable to $(shell ...), so PKG_CONFIG_PATH goes on pkg-config's own command line
PC := PKG_CONFIG_PATH='$(PKG_CONFIG_PATH)' $(PKG_CONFIG)

ifneq ($(shell $(PC) --exists 'granite >= 0.1' && echo yes),yes)
$(error granite.pc not found: set PKG_CONFIG_PATH to <granite prefix>/lib/pkgconfig)
endif
GRANITE_CFLAGS := $(shell $(PC) --cflags granite)
PLUGIN_DIR := $(shell $(PC) --variable=plugindir granite)

# -fvisibility=hidden: gr_plugin_query (GR_EXPORT) is the only exported symbol
$(OUT)/template_spring.so: template_spring.c
	$(CC) -std=c11 -Wall -Wextra -fPIC -fvisibility=hidden $(CFLAGS) $(GRANITE_CFLAGS) \
	    -shared -o $@ $< -lm

install: $(OUT)/template_spring.so
	install -m 755 $< $(PLUGIN_DIR)/

.PHONY: install
