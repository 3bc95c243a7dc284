/* Memory of qemu's mps2-an500 (Cortex-M7) for tools/cross.sh: code and
 * constants in the 4 MB SSRAM at 0 (the vector table first), data, .bss
 * and the stack in the 16 MB PSRAM at 0x60000000 (qemu loads both from the
 * ELF file, so .data is not copied at start). */
MEMORY {
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x60000000, LENGTH = 16M
}
ENTRY(gf_m7_reset)
SECTIONS {
    .text : {
        KEEP(*(.vectors))
        *(.text*)
        KEEP(*(.init)) KEEP(*(.fini))
        *(.rodata*)
        . = ALIGN(4);
    } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .preinit_array : {
        PROVIDE(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE(__preinit_array_end = .);
    } > RAM
    .init_array : {
        PROVIDE(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) PROVIDE(__init_array_end = .);
    } > RAM
    .fini_array : {
        PROVIDE(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array)) PROVIDE(__fini_array_end = .);
    } > RAM
    .data : { *(.data*) . = ALIGN(8); } > RAM
    .bss (NOLOAD) : { __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end__ = .; } > RAM
    end = .;
    PROVIDE(_end = .);
    PROVIDE(__end__ = .);
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    PROVIDE(__stack = __stack_top);
}
