from flightid.cli import main

raise SystemExit(main())
