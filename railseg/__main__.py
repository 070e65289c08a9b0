from railseg.cli import main

main()
