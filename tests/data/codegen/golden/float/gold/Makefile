# Build of the generated controller "gold" without CMake.
#   make          the example, which runs the test vectors
#   make check    build and run it
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Wpedantic -Wconversion
OBJS = gold.o gold_data.o

all: gold_example

gold.o: gold.c gold.h gold_internal.h
	$(CC) $(CFLAGS) -c -o gold.o gold.c
gold_data.o: gold_data.c gold.h gold_internal.h
	$(CC) $(CFLAGS) -c -o gold_data.o gold_data.c
gold_example: main.c gold_vectors.c gold_vectors.h $(OBJS)
	$(CC) $(CFLAGS) -o gold_example main.c gold_vectors.c $(OBJS)

check: gold_example
	./gold_example

clean:
	rm -f $(OBJS) gold_example

.PHONY: all check clean
