"""`python -m furl_twin` is the `furl-twin` command."""
from furl_twin.cli.main import main

raise SystemExit(main())
