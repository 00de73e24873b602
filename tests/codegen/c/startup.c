/*
 * Minimal Cortex-M3 startup for the STM32F100 (QEMU machine stm32vldiscovery): vector table,
 * .data copy, .bss clear, newlib semihosting init, then exit(main()). The initial stack pointer
 * is the first word of the table and is emitted by the linker script (stm32f100.ld), so this file
 * needs no object-to-function pointer casts.
 */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss;
extern int main(void);
extern void initialise_monitor_handles(void);

void Reset_Handler(void);
void Fault_Handler(void);

void Reset_Handler(void)
{
    uint32_t *src = &_sidata;
    uint32_t *dst;
    for (dst = &_sdata; dst < &_edata; ++dst) {
        *dst = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0u;
    }
    initialise_monitor_handles();
    exit(main());
}

/* Any fault: leave QEMU through semihosting with a distinctive status instead of hanging. */
void Fault_Handler(void)
{
    exit(99);
}

/* Exceptions 1..6: Reset, NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".isr_vector"), used))
void (*const vector_table[6])(void) = {
    Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
};
