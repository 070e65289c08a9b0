from railseg.cli import entry

entry()
