module tacticdsl/ssltools

go 1.25.0

require github.com/RoboCup-SSL/ssl-go-tools v1.12.0

require (
	github.com/libp2p/go-reuseport v0.4.0 // indirect
	github.com/pkg/errors v0.9.1 // indirect
	golang.org/x/net v0.55.0 // indirect
	golang.org/x/sys v0.45.0 // indirect
	google.golang.org/protobuf v1.36.11 // indirect
)
