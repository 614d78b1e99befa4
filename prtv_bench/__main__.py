from prtv_bench.cli import main

main()
