// Start Swagger UI on /docs (the page is backend/flightid/api/routes/frontend.py DOCS_PAGE).
window.ui = window.SwaggerUIBundle({ url: '/openapi.json', dom_id: '#swagger-ui', deepLinking: true });
