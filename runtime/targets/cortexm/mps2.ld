/* mps2.ld: minimal memory map for the qemu machines mps2-an385 (Cortex-M3)
 * and mps2-an386 (Cortex-M4F): code and data in the 4 MB SSRAM1 at 0 (qemu
 * loads the ELF there directly, so .data needs no copy), the stack at the
 * top of the first MB of SSRAM2 (0x20000000).  The vector table comes
 * first (the core reads SP and the reset vector from address 0). */
ENTRY(pz_reset)

MEMORY
{
    CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
    DATA (rw)  : ORIGIN = 0x20000000, LENGTH = 1M
}

SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > CODE
    .text : {
        *(.text*)
        KEEP(*(.init)) KEEP(*(.fini))
        *(.rodata*)
        . = ALIGN(4);
    } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .init_array : {
        PROVIDE_HIDDEN(__init_array_start = .);
        KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
        PROVIDE_HIDDEN(__init_array_end = .);
    } > CODE
    .fini_array : {
        PROVIDE_HIDDEN(__fini_array_start = .);
        KEEP(*(.fini_array*))
        PROVIDE_HIDDEN(__fini_array_end = .);
    } > CODE
    .data : { *(.data*) . = ALIGN(4); } > DATA
    .bss (NOLOAD) : {
        __bss_start__ = .;
        *(.bss*) *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > DATA
    end = .;
    __end__ = .;
    __stack = ORIGIN(DATA) + LENGTH(DATA);
    __StackTop = __stack;
}
