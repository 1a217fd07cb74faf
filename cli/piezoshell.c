/* piezoshell.c: placeholder main until the CLI lands (foundation issue). */
#include <stdio.h>
int main(void) { return 0; }
