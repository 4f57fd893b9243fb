/* geode_selftest.c - a workload with known instruction counts for the
 * Geode instruction counter (tools/geode): three steps, each one loop of
 * 100 iterations of fld, fmul, fadd, fdiv, fsqrt, fstp, dec, jnz. */
void qmb_geode_step_begin(void);
void qmb_geode_step_end(void);
__attribute__((noinline, used)) void qmb_geode_step_begin(void) { __asm__ volatile(""); }
__attribute__((noinline, used)) void qmb_geode_step_end(void) { __asm__ volatile(""); }

int main(void) {
  for (int s = 0; s < 3; s++) {
    qmb_geode_step_begin();
    __asm__ volatile(
        "movl $100, %%ecx\n\t"
        "fld1\n\t"
        "1:\n\t"
        "fld %%st(0)\n\t"
        "fmul %%st(0), %%st\n\t"
        "fadd %%st(1), %%st\n\t"
        "fdiv %%st(1), %%st\n\t"
        "fsqrt\n\t"
        "fstp %%st(0)\n\t"
        "decl %%ecx\n\t"
        "jnz 1b\n\t"
        "fstp %%st(0)\n\t"
        :
        :
        : "ecx", "cc");
    qmb_geode_step_end();
  }
  return 0;
}
