/* startup.c: vector table and reset handler for the qemu Cortex-M deploy
 * harness (mps2-an385: Cortex-M3, mps2-an386: Cortex-M4F).
 *
 * Reset: set the stack, enable the FPU when the build uses it (CPACR CP10
 * and CP11 full access; without it the first float instruction faults),
 * then newlib's _start (rdimon.specs: semihosting I/O, clears .bss, calls
 * main and exit).  Faults end the run through semihosting with status 3 so
 * that a crash never looks like a pass.
 */
#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

extern uint32_t __stack;
extern void _start(void);
void pz_reset(void);
void pz_fault(void);
void _init(void);
void _fini(void);

/* crti/crtn are not linked (-nostartfiles): newlib's init/fini arrays
 * still call these. */
void _init(void)
{
}

void _fini(void)
{
}

void pz_reset(void)
{
#if defined(__ARM_FP)
    /* SCB->CPACR |= CP10, CP11 full access */
    *(volatile uint32_t *)0xE000ED88u |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    _start();
    for (;;) {
    }
}

void pz_fault(void)
{
    _exit(3);
}

__attribute__((section(".vectors"), used))
static const void *const pz_vectors[16] = {
    &__stack,   /* initial SP        */
    pz_reset,   /* reset             */
    pz_fault,   /* NMI               */
    pz_fault,   /* HardFault         */
    pz_fault,   /* MemManage         */
    pz_fault,   /* BusFault          */
    pz_fault,   /* UsageFault        */
    0, 0, 0, 0,
    pz_fault,   /* SVC               */
    pz_fault,   /* DebugMon          */
    0,
    pz_fault,   /* PendSV            */
    pz_fault    /* SysTick           */
};
