/*
 * Start of a program on qemu's mps2-an500 board (a Cortex-M7), for
 * tools/cross.sh: the vector table at address 0, the FPU switched on, then
 * newlib's _start (rdimon-crt0: zeroes .bss, opens the semihosting streams,
 * calls main and exits through semihosting with main's status). A fault
 * ends the emulation through semihosting instead of spinning.
 */
#include <stdint.h>

extern char __stack_top[];
extern void _start(void);

void gf_m7_reset(void);
void gf_m7_fault(void);
void _init(void);
void _fini(void);

void gf_m7_reset(void)
{
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;   /* CPACR: CP10 and CP11 (the FPU), full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {}
}

void gf_m7_fault(void)
{
    /* SYS_EXIT (0x18) with ADP_Stopped_RunTimeErrorUnknown (0x20023) */
    __asm__ volatile("movs r0, #0x18\n\tldr r1, =0x20023\n\tbkpt 0xab" ::: "r0", "r1", "memory");
    for (;;) {}
}

/* newlib's init and fini arrays run from here; nothing else to do */
void _init(void) {}
void _fini(void) {}

__attribute__((section(".vectors"), used)) void (*const gf_m7_vectors[16])(void) = {
    (void (*)(void))(uintptr_t)__stack_top, gf_m7_reset,
    gf_m7_fault, gf_m7_fault, gf_m7_fault, gf_m7_fault, gf_m7_fault,  /* NMI, HardFault, MemManage, BusFault, UsageFault */
    0, 0, 0, 0,
    gf_m7_fault, gf_m7_fault, 0, gf_m7_fault, gf_m7_fault,            /* SVC, DebugMon, -, PendSV, SysTick */
};
