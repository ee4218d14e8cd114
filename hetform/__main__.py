from hetform.cli import main

main()
