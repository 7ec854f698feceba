# The examples, built against an installed libhdp the way a user's program
# is (`make install PREFIX=...` first; pkg-config must find hdp.pc):
#   make -C tools/examples [OUT=dir] [PKG_CONFIG_PATH=$PREFIX/lib/pkgconfig]
CC  ?= cc
OUT ?= .

all: $(OUT)/teach_ask $(OUT)/cloud_bow

$(OUT)/teach_ask: teach_ask.c
	$(CC) -std=c11 -O2 -Wall -o $@ $< $$(pkg-config --static --cflags --libs hdp)

$(OUT)/cloud_bow: cloud_bow.c
	$(CC) -std=c11 -O2 -Wall -c -o $(OUT)/cloud_bow.o $< $$(pkg-config --cflags hdp-features)
	$(CC) -o $@ $(OUT)/cloud_bow.o $$(pkg-config --static --libs hdp-features)

.PHONY: all
